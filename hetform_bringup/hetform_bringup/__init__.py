"""hetform_bringup: scenario files, the ``hetform`` command line, launching, recording and reports.

Configuration flows one way (docs/architecture.md): a scenario YAML file is validated into
frozen dataclasses (:mod:`.scenario`), checked against the paper's assumptions and gain
conditions (:mod:`.check`), and turned into per-node ``ros__parameters`` (:mod:`.params`).
No node reads the scenario file itself.
"""

__version__ = "0.1.0"
