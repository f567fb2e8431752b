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

    room = digests("room_") | digests("wide_")  # the training room's textures, the wide looks included
    assert room.isdisjoint(digests("urban_"))
    assert room.isdisjoint(digests("parking_"))
    for name in ("urban", "parking"):
        scene = SCENES[name]
        families = {scene.floor_texture, scene.wall_texture, scene.player_texture} | {
            b.texture for b in scene.obstacles
        }
        assert not any(f.startswith(("room_", "wide_")) for f in families)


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


def test_wide_looks_draw_from_the_wide_families_only_when_augmenting_the_room():
    # The default ("scene") draws exactly what it drew before the option existed: same looks, same images.
    stock = parallel_env(observation="image", image_size=48, augment=True, num_distractors=4)
    scene = parallel_env(
        observation="image", image_size=48, augment=True, num_distractors=4, augment_looks="scene"
    )
    for s in range(3):
        a, _ = stock.reset(seed=s)
        b, _ = scene.reset(seed=s)
        assert np.array_equal(a["tracker"], b["tracker"])
        assert np.array_equal(stock.world.appearance, scene.world.appearance)
        assert stock.world.appearance.max() < FAMILIES["room_player"].count
    stock.close()
    scene.close()

    wide = parallel_env(
        observation="image", image_size=48, augment=True, num_distractors=4, augment_looks="wide"
    )
    looks, distinct = set(), set()
    for s in range(40):
        wide.reset(seed=s)
        looks |= set(wide.world.appearance.tolist())
        distinct.add(len(set(wide.world.appearance.tolist())))
    wide.close()
    assert max(looks) >= FAMILIES["room_player"].count  # beyond the room's 8 looks
    assert len(looks) > 40
    assert 1 in distinct and max(distinct) >= 4  # all players alike now and then, and many looks too

    # Without augment, or outside the training room, the option changes nothing.
    for kwargs in ({"augment": False}, {"scene": "urban", "augment": True}):
        a_env = parallel_env(observation="image", image_size=48, **kwargs)
        b_env = parallel_env(observation="image", image_size=48, augment_looks="wide", **kwargs)
        a, _ = a_env.reset(seed=5)
        b, _ = b_env.reset(seed=5)
        assert np.array_equal(a["tracker"], b["tracker"])
        a_env.close()
        b_env.close()


def test_wide_families_are_random_palettes_of_every_pattern():
    images = generate(FAMILIES["wide_player"])
    assert len(images) == 64 and len({image_digest(i) for i in images}) == 64
    assert set(FAMILIES["wide_floor"].patterns) == {"checker", "stripes", "noise", "planks", "bricks"}
    # Mean colours spread over the RGB cube (a fixed palette would cluster them).
    means = np.array([i.reshape(-1, 3).mean(0) for i in images])
    assert means.std(axis=0).min() > 30


def test_augment_looks_is_validated():
    with pytest.raises(ValueError, match="augment_looks='all' invalid; valid: \\['scene', 'wide'\\]"):
        parallel_env(augment_looks="all")
