"""Stage 2 (SPEC section 5): DAgger from the meta tracker (teacher) to the visual tracker (student).

- :mod:`~sb3_avt.distill.beta`: beta schedules (teacher's action executed with probability beta).
- :mod:`~sb3_avt.distill.buffer`: the episode buffer (compressed frames, labels, stored states) and
  its window sampling.
- :mod:`~sb3_avt.distill.sampler`: the sampler that runs the student while the teacher labels;
  :mod:`~sb3_avt.distill.workers` runs samplers in their own processes.
- :mod:`~sb3_avt.distill.learner`: truncated-BPTT KL(teacher || student) updates and the flip
  augmentation.
- :mod:`~sb3_avt.distill.trainer`: samplers + buffer + learner with ratio control, checkpoints,
  logging and the final pool entry; ``python -m sb3_avt.distill`` is its entry point.
"""

from sb3_avt.distill.beta import BetaSchedule, ConstantBeta, ExponentialBeta, HeldBeta, LinearBeta, make_beta
from sb3_avt.distill.buffer import Episode, EpisodeBuffer, WindowBatch
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import DaggerLearner, flip_windows, kl_teacher_student
from sb3_avt.distill.sampler import DaggerSampler, make_sampler
from sb3_avt.distill.trainer import DaggerTrainer, make_evaluator

__all__ = [
    "BetaSchedule",
    "ConstantBeta",
    "DaggerLearner",
    "DaggerSampler",
    "DaggerTrainer",
    "DistillConfig",
    "Episode",
    "EpisodeBuffer",
    "ExponentialBeta",
    "HeldBeta",
    "LinearBeta",
    "WindowBatch",
    "flip_windows",
    "kl_teacher_student",
    "make_beta",
    "make_evaluator",
    "make_sampler",
]
