"""The sections of the reproduction report (analysis/report.py assembles them), a concern a
module: runs.py the runs and how to make them again, settings.py the primary run's setup,
statistics.py the statistics per cell, the paired comparison and Table I, v1.py the claims by
v1's rules and their sensitivity maps, v2.py the claims by v2's sequential rules and relaying's
value, crowding.py the crowding measures, beyond.py the algorithms beyond the paper,
ablation.py the CAN baseline's ablation, definitions.py the definitions."""
