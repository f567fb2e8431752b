"""Scenes: layouts, defaults, appearances, and no texture shared between training and test scenes."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_avt.envs import SCENES, get_scene, parallel_env
from sb3_avt.envs.textures import FAMILIES, generate, image_digest, texture_files


def test_scene_defaults():
    assert get_scene("simple_room").default_distractors == 2
    assert get_scene("urban").default_distractors == 4
    assert get_scene("parking").default_distractors == 2
    assert get_scene("urban").distinct_appearances == 4
    assert get_scene("parking").distinct_appearances == 1


def test_test_scenes_reuse_no_training_texture():
    def digests(prefix: str) -> set[str]:
        return {
            image_digest(img)
            for name, fam in FAMILIES.items()
            if name.startswith(prefix)
            for img in generate(fam)
        }

    room = digests("room_")
    assert room.isdisjoint(digests("urban_"))
    assert room.isdisjoint(digests("parking_"))
    for name in ("urban", "parking"):
        scene = SCENES[name]
        families = {scene.floor_texture, scene.wall_texture, scene.player_texture} | {
            b.texture for b in scene.obstacles
        }
        assert not any(f.startswith("room_") for f in families)


def test_texture_cache_files_exist_and_unknown_family_errors():
    paths = texture_files("room_player")
    assert len(paths) == FAMILIES["room_player"].count
    with pytest.raises(ValueError, match="unknown texture family"):
        texture_files("nope")


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_spawn_is_in_free_space_with_target_in_view(scene):
    env = parallel_env(scene=scene, num_distractors=(0, 4))
    spec = get_scene(scene)
    for s in range(15):
        _, infos = env.reset(seed=s)
        assert infos["tracker"]["target_visible"]
        for pose in env.world_poses():
            assert spec.is_free(pose[:2])
    env.close()


def test_parking_players_all_look_the_same_and_urban_look_alikes_happen():
    env = parallel_env(scene="parking")
    env.reset(seed=0)
    assert len(set(env.world.appearance.tolist())) == 1
    env.close()
    env = parallel_env(scene="urban")
    repeats = 0
    for s in range(10):
        env.reset(seed=s)
        looks = env.world.appearance[1:]
        repeats += len(set(looks.tolist())) < len(looks)
    env.close()
    assert repeats > 0


def test_augmentation_changes_the_room_between_episodes():
    env = parallel_env(observation="image", image_size=48, augment=True, num_distractors=0)
    images = []
    for s in range(4):
        obs, _ = env.reset(seed=s)
        images.append(obs["tracker"].astype(np.int32))
    env.close()
    assert all(np.abs(images[0] - im).mean() > 5 for im in images[1:])


def test_the_pose_bound_covers_every_scene() -> None:
    """``MAX_RHO_OBS`` bounds ``rho / 2.5``: no two players in any scene are farther apart."""
    import math

    from sb3_avt.envs.constants import MAX_RHO_OBS, RHO_OBS_SCALE
    from sb3_avt.envs.scenes import SCENES

    for name, scene in SCENES.items():
        diagonal = math.hypot(2 * scene.half_x, 2 * scene.half_y)
        assert diagonal * RHO_OBS_SCALE < MAX_RHO_OBS, name
