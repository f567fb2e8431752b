"""Reporting: tables, pictures and READMEs made from the numbers that evaluation measured.

Nothing here plays a game. Each module reads results (objects or the JSON files of
:mod:`sb3_avt.measure.results`) and writes Markdown or figures, the way SB3's ``results_plotter``
draws what ``evaluate_policy`` and the monitor recorded:

- :mod:`~sb3_avt.reporting.tables`: the one cell format (``value ± se``) and Markdown table
  builder, and the summary tables (Markdown, plain text, rich);
- :mod:`~sb3_avt.reporting.comparison`: our rows beside the paper's, normalised reward;
- :mod:`~sb3_avt.reporting.results_readme`: ``results/README.md`` from every results file, led by
  :mod:`~sb3_avt.reporting.headline` (the shipped methods beside the paper, named by
  :mod:`~sb3_avt.reporting.shipped`'s ``results/shipped.yaml``) and ending with
  :mod:`~sb3_avt.reporting.history` (every other row, every study folder);
- :mod:`~sb3_avt.reporting.meta_readme`, :mod:`~sb3_avt.reporting.two_stage_readme`,
  :mod:`~sb3_avt.reporting.adversarial_readme`: the stages' own READMEs and plots;
- :mod:`~sb3_avt.reporting.curves`: tensorboard scalars of runs as a picture.
"""

from sb3_avt.reporting.tables import format_table, markdown_table, print_table, summary_markdown, value_se

__all__ = ["format_table", "markdown_table", "print_table", "summary_markdown", "value_se"]
