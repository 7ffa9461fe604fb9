"""``python -m hlip``: the ``hlip`` executable (:func:`hlip._entry.run`: the same start-up signal
handling, then :func:`hlip.cli.run`), for environments where the console script is not on PATH."""

from hlip._entry import run

__all__: list[str] = []

if __name__ == "__main__":
    run()
