"""Mirror symmetry of Cassie's walk (issue 9): ``model`` lists the model's left/right asymmetries,
``run SAG COR VX VY`` runs a command against its mirror tick by tick (hlip.experiments.mirror).

    .venv/bin/python scripts/diagnostics/mirror.py model
    .venv/bin/python scripts/diagnostics/mirror.py run p1 p1 0 0.3 --mirror-start --symmetric-model
"""

from hlip.experiments.mirror import main

if __name__ == "__main__":
    raise SystemExit(main())
