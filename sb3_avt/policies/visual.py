"""The visual tracker's network (SPEC section 5) as an SB3 recurrent actor-critic policy.

Network at the paper's sizes (``120 x 120 x 3`` image in, LeakyReLU after each conv, no padding in
the ConvNet)::

    image (3, 120, 120) -> C5x5-32 S2 (58) -> MP2 (29) -> C5x5-64 S1 groups=2 (25) -> MP2 (12)
          -> C3x3-128 S1 (10): the CNN map x_t (128, 10, 10)                    [TrackerCNN]
    ConvLSTM(128 -> 128, 5x5, padding 2) over x_t -> h_t (128, 10, 10)
    a_t = hardsigmoid(C1x1-16(h_t)), each channel repeated x8 -> (128, 10, 10)
    x_t * a_t -> C1x1-16 + ReLU -> flatten (1600) -> LayerNorm -> LSTM(256)   [RecurrentAttentionCore]
          -> actor Linear(256, 7), critic Linear(256, 1)                        [SB3 heads]

With ``attention=False`` (the "w/o recurrent attention" ablation) the ConvLSTM and the attention
conv are dropped and x_t goes straight to the C1x1-16. The paddings are those of the reference code
(``perception.Tiny``): the ConvNet uses none, which is what takes 120 to 10 (115 to 122 all give
10 x 10).

Sizes: the ConvLSTM's width (``conv_lstm_channels``, 128 above) and kernel (``conv_lstm_kernel``,
5), the attention and feature channels (16, 16) and the LSTM (256) are constructor arguments, the
paper's values the defaults (the ``cpu`` distillation preset uses a 32-channel 3x3 ConvLSTM). The
head adapts to the image: a square image of side ``s`` in :data:`VALID_IMAGE_SIZES` (59..512) gives
a CNN map of side ``S = cnn_output_side(s)`` >= 3, the ConvLSTM is padded to keep that side, and the
LayerNorm and LSTM take ``feature_channels * S * S`` features. The figures below are for the paper's
sizes.

How the ConvLSTM state rides in SB3's recurrent state: sb3_contrib's ``RecurrentPPO`` and its
rollout buffer know only ``policy.lstm_actor`` and its ``(h, c)`` of shape ``(num_layers, n_envs,
hidden_size)``: they allocate, store, reset (``(1 - episode_start) * state``) and slice it per
sequence without looking inside. :class:`RecurrentAttentionCore` is an ``nn.LSTM`` look-alike whose
``hidden_size`` is ``256 + 128 * 10 * 10 = 13056``: ``h = [h_lstm, flat(h_convlstm)]`` and
``c = [c_lstm, flat(c_convlstm)]``. The features extractor is the ConvNet alone (12800 features); the
attention, the 1x1 convs, the LayerNorm and the LSTM(256) all run inside the core, so both the stock
per-step ``_process_sequence`` and the fused one of :mod:`~sb3_avt.policies.fast_recurrent` (one
call per sequence from the stored state, zeroed where the sequence starts an episode) drive it
unchanged, and an episode start resets the ConvLSTM state together with the LSTM state.

Critic: the value head reads the core's output (``shared_lstm`` in sb3_contrib terms), but unlike
the stock ``shared_lstm`` the value loss also trains the core and the ConvNet, as in the reference
A3C where actor and critic share the whole encoder. A separate critic core would double the
ConvLSTM, by far the largest cost (about 330 M multiply-adds per frame against 31 M for the
ConvNet), and the stock ``enable_critic_lstm=False`` critic (a Linear on the CNN map) would have
neither memory nor attention. ``detach_critic=True`` gives the stock, detached behaviour (the
critic is not needed at all for DAgger, SPEC section 5).

Memory: the rollout buffer keeps four float32 arrays of the state (``h`` and ``c``, for ``pi`` and
for ``vf``; the latter are copies here since the core is shared) of ``(n_steps, 1, n_envs,
13056)``, i.e. 204 KiB per env step, on top of the 169 KiB of the float32 image. That is 102 MiB
of states for ``n_steps=128, n_envs=4``, 408 MiB for ``n_steps=256, n_envs=8`` and 3.2 GiB for
``n_steps=2048, n_envs=8``; ``buffer.get`` transiently copies them once more. With
``attention=False`` the state is the LSTM's alone (4 KiB per env step).
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.preprocessing import is_image_space_channels_first
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_avt.policies.fast_recurrent import FastRecurrentActorCriticPolicy

#: Channels of the CNN map, and its side at the paper's 120 x 120 image.
MAP_CHANNELS, MAP_SIDE = 128, 10
#: The smallest CNN map side the recurrent head is built for (a 3 x 3 ConvLSTM kernel still sees
#: neighbours there).
MIN_MAP_SIDE = 3


def cnn_output_side(side: int) -> int:
    """Side of the CNN map for an input image side (no padding anywhere; <= 0 means too small)."""
    side = (side - 5) // 2 + 1  # C5x5 S2
    side = ((side // 2) - 4) // 2  # MP2, C5x5 S1, MP2
    return side - 2  # C3x3 S1


#: Image sides the network takes (square images; 120, the paper's, gives the 10 x 10 map). The
#: recurrent head adapts to the map side: its ConvLSTM is padded to keep the side and the LayerNorm
#: and LSTM are sized ``feature_channels * side ** 2``.
VALID_IMAGE_SIZES: tuple[int, ...] = tuple(s for s in range(1, 513) if cnn_output_side(s) >= MIN_MAP_SIDE)


def _image_space(observation_space: spaces.Space, image_key: str) -> spaces.Box:
    if isinstance(observation_space, spaces.Dict):
        if image_key not in observation_space.spaces:
            raise ValueError(
                f"observation space has no {image_key!r} key (image_key); it has {list(observation_space.spaces)}"
            )
        observation_space = observation_space[image_key]
    if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 3:
        raise ValueError(
            f"the tracker needs an RGB image Box (3, H, W) or (H, W, 3), got {observation_space}"
        )
    return observation_space


class TrackerCNN(BaseFeaturesExtractor):
    """The visual tracker's ConvNet: image -> the ``128 x 10 x 10`` map, flattened (12800 features).

    Args:
        observation_space: a ``Box`` RGB image, channels first (as after SB3's ``VecTransposeImage``)
            or last (as the env gives it), or a ``Dict`` holding one under ``image_key`` (the
            teacher-student env's ``observation="both"``); other keys are ignored.
        image_key: the ``Dict`` key of the image.

    Raises:
        ValueError: not an RGB image, or a side outside :data:`VALID_IMAGE_SIZES`.
    """

    def __init__(self, observation_space: spaces.Space, image_key: str = "image") -> None:
        image_space = _image_space(observation_space, image_key)
        self.channels_first = is_image_space_channels_first(image_space)
        channels, height, width = (
            image_space.shape if self.channels_first else (image_space.shape[2], *image_space.shape[:2])
        )
        if channels != 3:
            raise ValueError(f"the tracker needs an RGB image (3 channels), got shape {image_space.shape}")
        if height != width or height not in VALID_IMAGE_SIZES:
            raise ValueError(
                f"image size {height}x{width} gives a {cnn_output_side(height)}x{cnn_output_side(width)} "
                f"CNN map; the recurrent head needs a square map of side >= {MIN_MAP_SIDE}, i.e. square "
                f"images of side {VALID_IMAGE_SIZES[0]}..{VALID_IMAGE_SIZES[-1]} (the paper uses 120)"
            )
        #: Side of the CNN map (10 at the paper's 120 x 120).
        self.map_side = cnn_output_side(height)
        super().__init__(observation_space, features_dim=MAP_CHANNELS * self.map_side**2)
        self.image_key = image_key if isinstance(observation_space, spaces.Dict) else None
        # Pooling before the activation: LeakyReLU is increasing, so max-pool then LeakyReLU equals
        # LeakyReLU then max-pool exactly, on a quarter of the elements (the parameters keep their
        # indices 0, 3 and 6 in the state_dict).
        self.cnn = nn.Sequential(
            nn.Conv2d(3, 32, 5, stride=2),
            nn.MaxPool2d(2, 2),
            nn.LeakyReLU(),
            nn.Conv2d(32, 64, 5, stride=1, groups=2),
            nn.MaxPool2d(2, 2),
            nn.LeakyReLU(),
            nn.Conv2d(64, MAP_CHANNELS, 3, stride=1),
            nn.LeakyReLU(),
            nn.Flatten(),
        )

    def forward(self, observations: th.Tensor | dict[str, th.Tensor]) -> th.Tensor:
        """Map ``(B, 3, H, W)`` (or ``(B, H, W, 3)``) images, already scaled by SB3, to ``(B, 128 * side ** 2)``."""
        images = observations[self.image_key] if self.image_key is not None else observations
        if not self.channels_first:
            images = images.permute(0, 3, 1, 2)
        return self.cnn(images)


class RecurrentAttentionCore(nn.Module):
    """ConvLSTM attention + C1x1 + LayerNorm + LSTM, with the ``nn.LSTM`` interface.

    ``forward(maps, (h, c))`` takes the flattened CNN maps sequence-first, ``(T, N, 128 * S * S)``
    (``S`` the map side), and the packed states ``(1, N, hidden_size)``; it returns the LSTM output
    ``(T, N, lstm_hidden_size)`` and the packed final states. ``h = [h_lstm, flat(h_convlstm)]``,
    ``c`` likewise, so ``hidden_size = lstm_hidden_size + conv_lstm_channels * S * S`` (just
    ``lstm_hidden_size`` without attention). The ConvLSTM's input convolution runs once over all
    ``T * N`` maps; only its hidden-state convolution is stepped in time.

    Args:
        lstm_hidden_size: units of the final LSTM (the paper: 256).
        attention: keep the recurrent attention branch (False: the ablation).
        attention_channels: channels of the attention conv, each repeated to gate
            ``128 / attention_channels`` CNN channels (ref: 16).
        feature_channels: channels of the C1x1 before the LayerNorm (ref: 16).
        kernel_size: the ConvLSTM kernel, odd (ref: 5).
        conv_lstm_channels: hidden channels of the ConvLSTM (ref: 128, the CNN map's); the
            ConvLSTM reads the 128-channel map whatever its own width.
        map_side: side of the CNN map (10 at the paper's 120 x 120 image).
    """

    num_layers = 1

    def __init__(
        self,
        lstm_hidden_size: int = 256,
        attention: bool = True,
        attention_channels: int = 16,
        feature_channels: int = 16,
        kernel_size: int = 5,
        conv_lstm_channels: int = MAP_CHANNELS,
        map_side: int = MAP_SIDE,
    ) -> None:
        super().__init__()
        sizes = {
            "lstm_hidden_size": lstm_hidden_size,
            "attention_channels": attention_channels,
            "feature_channels": feature_channels,
            "kernel_size": kernel_size,
            "conv_lstm_channels": conv_lstm_channels,
            "map_side": map_side,
        }
        bad = {k: v for k, v in sizes.items() if isinstance(v, bool) or not isinstance(v, int) or v < 1}
        if bad:
            raise ValueError(f"recurrent core sizes must be positive ints, got {bad}")
        if MAP_CHANNELS % attention_channels or kernel_size % 2 == 0:
            raise ValueError(
                f"attention_channels must divide {MAP_CHANNELS} and kernel_size be odd, "
                f"got {attention_channels} and {kernel_size}"
            )
        self.attention = attention
        self.lstm_hidden_size = lstm_hidden_size
        self.map_side = map_side
        self.conv_lstm_channels = conv_lstm_channels
        self.input_size = MAP_CHANNELS * map_side * map_side
        self.conv_state_size = conv_lstm_channels * map_side * map_side if attention else 0
        self.hidden_size = lstm_hidden_size + self.conv_state_size
        if attention:
            padding = kernel_size // 2
            self.conv_lstm_input = nn.Conv2d(
                MAP_CHANNELS, 4 * conv_lstm_channels, kernel_size, padding=padding
            )
            self.conv_lstm_hidden = nn.Conv2d(
                conv_lstm_channels, 4 * conv_lstm_channels, kernel_size, padding=padding, bias=False
            )
            self.attention_conv = nn.Conv2d(conv_lstm_channels, attention_channels, 1)
            self.repeats = MAP_CHANNELS // attention_channels
        self.feature_conv = nn.Conv2d(MAP_CHANNELS, feature_channels, 1)
        self.norm = nn.LayerNorm(feature_channels * map_side * map_side)
        self.lstm = nn.LSTM(feature_channels * map_side * map_side, lstm_hidden_size)

    def forward(
        self, maps: th.Tensor, states: tuple[th.Tensor, th.Tensor]
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        """Run ``T`` steps; see the class docstring for the shapes."""
        n_steps, n_seq, _ = maps.shape
        h, c = states
        lstm_states = (
            h[..., : self.lstm_hidden_size].contiguous(),
            c[..., : self.lstm_hidden_size].contiguous(),
        )
        side = self.map_side
        x = maps.reshape(n_steps * n_seq, MAP_CHANNELS, side, side)
        conv_states: list[th.Tensor] = []
        if self.attention:
            x, conv_states = self._attend(x, n_steps, n_seq, h, c)
        features = th.relu(self.feature_conv(x)).reshape(n_steps, n_seq, -1)
        output, (h_lstm, c_lstm) = self.lstm(self.norm(features), lstm_states)
        if not self.attention:
            return output, (h_lstm, c_lstm)
        h_conv, c_conv = (s.reshape(1, n_seq, -1) for s in conv_states)
        return output, (th.cat([h_lstm, h_conv], dim=-1), th.cat([c_lstm, c_conv], dim=-1))

    def _attend(
        self, x: th.Tensor, n_steps: int, n_seq: int, h: th.Tensor, c: th.Tensor
    ) -> tuple[th.Tensor, list[th.Tensor]]:
        """ConvLSTM over the maps ``x`` ``(T * N, 128, S, S)``; returns ``x * attention`` and (h, c)."""
        side, width = self.map_side, self.conv_lstm_channels
        shape = (n_seq, width, side, side)
        h_conv = h[0, :, self.lstm_hidden_size :].reshape(shape)
        c_conv = c[0, :, self.lstm_hidden_size :].reshape(shape)
        input_gates = self.conv_lstm_input(x).reshape(n_steps, n_seq, 4 * width, side, side)
        hidden_maps = []
        for t in range(n_steps):
            gate_i, gate_f, gate_o, gate_g = (input_gates[t] + self.conv_lstm_hidden(h_conv)).chunk(4, dim=1)
            c_conv = th.sigmoid(gate_f) * c_conv + th.sigmoid(gate_i) * th.tanh(gate_g)
            h_conv = th.sigmoid(gate_o) * th.tanh(c_conv)
            hidden_maps.append(h_conv)
        hidden = th.stack(hidden_maps).reshape(n_steps * n_seq, *shape[1:])
        # Attention channel k gates CNN channels k * repeats .. (k + 1) * repeats - 1 (ref: repeat_interleave).
        attention = nn.functional.hardsigmoid(self.attention_conv(hidden)).repeat_interleave(
            self.repeats, dim=1
        )
        return x * attention, [h_conv, c_conv]


class VisualTrackerPolicy(FastRecurrentActorCriticPolicy):
    """The visual tracker as a recurrent actor-critic policy for ``RecurrentPPO`` (and DAgger).

    Use it as the ``policy`` of a stock ``RecurrentPPO`` on an image env (``observation="image"``)
    or on the teacher-student env (``observation="both"``: only the ``"image"`` key is read). SB3
    transposes the image to channels-first and divides it by 255 itself. The module docstring
    explains how the ConvLSTM state is carried, the critic and the buffer's memory cost.

    Args:
        observation_space: see :class:`TrackerCNN`.
        action_space: ``Discrete(7)`` in this game (any SB3 action space works).
        lr_schedule: learning-rate schedule.
        attention: keep the recurrent attention branch (False: the "w/o recurrent attention"
            ablation, whose state is the LSTM's alone).
        detach_critic: stop the value loss at the core, as sb3_contrib's ``shared_lstm`` does
            (default False: the value loss trains the shared encoder too).
        lstm_hidden_size: units of the final LSTM (the paper: 256).
        conv_lstm_channels: hidden channels of the ConvLSTM (the paper: 128).
        conv_lstm_kernel: the ConvLSTM's kernel size, odd (the paper: 5).
        attention_channels: channels of the attention conv, dividing 128 (the paper: 16).
        feature_channels: channels of the C1x1 before the LayerNorm (the paper: 16).
        net_arch: hidden layers of the heads; ``None`` means none (actor FC(7), critic FC(1)).
        features_extractor_class: the ConvNet (a :class:`TrackerCNN`).
        features_extractor_kwargs: e.g. ``{"image_key": "image"}`` for ``Dict`` spaces.
        shared_lstm: must be True (the critic uses the actor's core); accepted for ``load``.
        enable_critic_lstm: must be False; accepted for ``load``.
        n_lstm_layers: must be 1.
        **kwargs: the rest of ``RecurrentActorCriticPolicy``'s arguments.

    Raises:
        ValueError: a bad image size (see :class:`TrackerCNN`) or an unsupported LSTM option.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        attention: bool = True,
        detach_critic: bool = False,
        lstm_hidden_size: int = 256,
        conv_lstm_channels: int = MAP_CHANNELS,
        conv_lstm_kernel: int = 5,
        attention_channels: int = 16,
        feature_channels: int = 16,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        features_extractor_class: type[BaseFeaturesExtractor] = TrackerCNN,
        features_extractor_kwargs: dict[str, Any] | None = None,
        shared_lstm: bool = True,
        enable_critic_lstm: bool = False,
        n_lstm_layers: int = 1,
        **kwargs: Any,
    ) -> None:
        if not shared_lstm or enable_critic_lstm or n_lstm_layers != 1 or kwargs.get("lstm_kwargs"):
            raise ValueError(
                "VisualTrackerPolicy has one recurrent core shared by actor and critic: it needs "
                "shared_lstm=True, enable_critic_lstm=False, n_lstm_layers=1 and no lstm_kwargs; got "
                f"shared_lstm={shared_lstm}, enable_critic_lstm={enable_critic_lstm}, "
                f"n_lstm_layers={n_lstm_layers}, lstm_kwargs={kwargs.get('lstm_kwargs')}"
            )
        if not issubclass(features_extractor_class, TrackerCNN):
            raise ValueError(f"features_extractor_class must be a TrackerCNN, got {features_extractor_class}")
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=[] if net_arch is None else net_arch,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            lstm_hidden_size=lstm_hidden_size,
            shared_lstm=True,
            enable_critic_lstm=False,
            **kwargs,
        )
        self.attention = attention
        self.detach_critic = detach_critic
        self.core_kwargs = {
            "conv_lstm_channels": conv_lstm_channels,
            "conv_lstm_kernel": conv_lstm_kernel,
            "attention_channels": attention_channels,
            "feature_channels": feature_channels,
        }
        # Replaces the parent's nn.LSTM(12800, 256), so the optimizer is rebuilt over the new parameters.
        self.lstm_actor = RecurrentAttentionCore(
            lstm_hidden_size,
            attention=attention,
            attention_channels=attention_channels,
            feature_channels=feature_channels,
            kernel_size=conv_lstm_kernel,
            conv_lstm_channels=conv_lstm_channels,
            map_side=self.features_extractor.map_side,
        )
        self.lstm_hidden_state_shape = (1, 1, self.lstm_actor.hidden_size)
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            attention=self.attention,
            detach_critic=self.detach_critic,
            lstm_hidden_size=self.lstm_output_dim,
            **self.core_kwargs,
            normalize_images=self.normalize_images,
            share_features_extractor=True,
        )
        return data

    def _latents(
        self, obs: th.Tensor, lstm_states: RNNStates, episode_starts: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, tuple[th.Tensor, th.Tensor]]:
        features = self.extract_features(obs)
        latent, states = self._process_sequence(features, lstm_states.pi, episode_starts, self.lstm_actor)
        latent_vf = latent.detach() if self.detach_critic else latent
        return self.mlp_extractor.forward_actor(latent), self.mlp_extractor.forward_critic(latent_vf), states

    def forward(
        self, obs: th.Tensor, lstm_states: RNNStates, episode_starts: th.Tensor, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor, RNNStates]:
        """Actions, values, log-probs and the new states (``vf`` states are the ``pi`` ones)."""
        latent_pi, latent_vf, states = self._latents(obs, lstm_states, episode_starts)
        distribution = self._get_action_dist_from_latent(latent_pi)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        actions = actions.reshape((-1, *self.action_space.shape))  # type: ignore[misc]
        return actions, self.value_net(latent_vf), log_prob, RNNStates(states, states)

    def evaluate_actions(
        self, obs: th.Tensor, actions: th.Tensor, lstm_states: RNNStates, episode_starts: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Values, log-probs of ``actions`` and entropies over padded sequences (the training pass)."""
        latent_pi, latent_vf, _ = self._latents(obs, lstm_states, episode_starts)
        distribution = self._get_action_dist_from_latent(latent_pi)
        return self.value_net(latent_vf), distribution.log_prob(actions), distribution.entropy()


#: Alias in the style of sb3_contrib's policy names ("CnnLstmPolicy", ...).
VisualLstmPolicy = VisualTrackerPolicy
