"""Adversarial testing (the paper's section 5.3): a frozen tracker against a target and distractors
that learn to beat it, starting from the pool's meta policies.

- :mod:`~sb3_avt.adversarial.trainer`: the config, one seed's run (:class:`AdversarialTest`, a
  RecurrentPPO loop over the adversaries) and :func:`run_seeds`;
- :mod:`~sb3_avt.adversarial.curves`: a seed's reward curve, the grid and the mean and SEM over seeds;
- :mod:`~sb3_avt.adversarial.runs`: every seed of every tracker into ``adversarial.json``;
- :mod:`~sb3_avt.adversarial.ray_tasks`: the seeds as Ray tasks.

The README and the plot are :mod:`sb3_avt.reporting.adversarial_readme`.
"""
