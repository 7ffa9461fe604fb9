"""Everything a user runs: the command lines of each layer and the interactive viewer.

:mod:`hlip.cli` (the ``hlip`` entry point) registers :mod:`~hlip.apps.hlip_cli` (``orbit``,
``stabilize``), :mod:`~hlip.apps.figures_cli` (``figures``), :mod:`~hlip.apps.aslip_cli` (``aslip``)
and :mod:`~hlip.apps.cassie_cli` (``cassie walk | push | view``). Nothing below imports this layer.
"""
