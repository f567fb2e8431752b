"""Student-driven Nav-0 / Nav-2 episodes: how the student's actions differ from the teacher's labels."""
import sys, numpy as np, torch as th
th.set_num_threads(1); th.set_flush_denormal(True)
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import teacher_entry
from sb3_avt.distill.sampler import make_sampler
from sb3_avt.envs.constants import ACTION_NAMES
from sb3_avt.pool.zoo import Zoo
step = int(sys.argv[1])
z = Zoo("zoo/meta"); stud = z.load(z.get("tracker", step), device="cpu").policy; stud.set_training_mode(False)
for nd in (0, 2):
    c = DistillConfig.from_preset("cpu", [f"game.num_distractors={nd}", "sampler.navigator_games=4", "sampler.navigator_from=0",
        "sampler.beta.hold=0", "sampler.beta.steps=1", "sampler.beta.start=0", "game.augment=false", "game.max_steps=300"])
    s = make_sampler(c, z, teacher_entry(z), stud, seed=123 + nd)
    s.beta_step = 10**9
    eps = s.collect(min_episodes=4)
    s.close()
    tp = np.concatenate([e.teacher_probs for e in eps]); sa = np.concatenate([e.student_actions for e in eps])
    agree = float(np.mean(tp.argmax(1) == sa))
    print(f"Nav-{nd} (plain room): lengths {[e.length for e in eps]}, success {[e.info.get('success') for e in eps]}, "
          f"top-1 agreement {agree:.2f}")
    print("  teacher mean probs:", {a: round(float(p), 2) for a, p in zip(ACTION_NAMES, tp.mean(0))})
    print("  student actions:   ", {a: round(float(np.mean(sa == i)), 2) for i, a in enumerate(ACTION_NAMES)})
