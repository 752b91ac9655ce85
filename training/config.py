"""Training configs: typed dataclasses read with `generator.config.load_config` (strict keys, ranges).

Defaults are the paper's settings (appendix "Training Details"); every ablation of the paper is a
config value (`model.trunk`, `model.input`, `model.joints`, `data.full_frame`). The YAML files in
configs/train/ only state what differs from these defaults.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from generator.config import ConfigError


@dataclass
class ModelConfig:
    trunk: str = field(default="trimmed", metadata=dict(choices=("trimmed", "resnet50")))
    """`trimmed`: the paper's 10-block trunk; `resnet50`: the untrimmed ResNet-50 (ablation)."""
    input: str = field(default="rgbd", metadata=dict(choices=("rgbd", "depth")))
    """`rgbd`: depth + registered colour (4 channels); `depth`: depth only (ablation)."""
    joints: str = field(default="all", metadata=dict(choices=("all", "root", "light")))
    """Joints predicted: `all` 21; `root` (HALNet root heatmap only); `light` (JORNet: wrist + tips)."""
    width: float = field(default=1.0, metadata=dict(min=0.01, max=4.0))
    """Channel width multiplier (1.0 = the paper). Smaller only for tests and quick experiments."""
    weights: str | None = None
    """Optional local weights file (a state dict or a checkpoint of this toolkit) to start from."""


@dataclass
class DataConfig:
    train: list[str] = field(default_factory=list)
    """Training data set folders: shard data sets (manifest.json + shards/) or SynthHands layouts."""
    val: list[str] = field(default_factory=list)
    """Validation data set folders (same formats); empty = no validation."""
    workers: int = field(default=2, metadata=dict(min=0, max=64))
    """DataLoader worker processes (0 = load in the training process)."""
    seed: int = field(default=0, metadata=dict(min=0))
    """Seed of shuffling, root noise and on-the-fly compositing (per epoch and sample)."""
    max_samples: int = field(default=0, metadata=dict(min=0))
    """Use only the first N samples of the training set (0 = all)."""
    frame_width: int = field(default=320, metadata=dict(min=16, max=1280))
    """Network frame size (the paper: 320x240; source frames are resized to it)."""
    frame_height: int = field(default=240, metadata=dict(min=16, max=960))
    crop_size: int = field(default=128, metadata=dict(min=16, max=512))
    """JORNet crop size in pixels (the paper: 128)."""
    heatmap_sigma: float = field(default=1.0, metadata=dict(min=0.1, max=10.0))
    """Std. dev. of the Gaussian heatmap targets, in heatmap pixels (1 px = 8 input pixels)."""
    root_noise_mm: float = field(default=25.0, metadata=dict(min=0.0, max=200.0))
    """JORNet: uniform noise in [-n, n] mm on each coordinate of the 3D root (the paper: 25)."""
    root_depth: str = field(default="sensor", metadata=dict(choices=("sensor", "joint")))
    """JORNet's crop depth z. `sensor`: the mean valid depth of the 5x5 window at the (noisy) root
    pixel, plus the z noise, as the tracker measures it at test time (the skin in front of the
    joint); `joint`: the root joint's own depth plus noise (the paper's text). docs/tracker.md."""
    full_frame: bool = False
    """JORNet: no crop, regress global 3D from the full frame (the paper's single-CNN ablation)."""
    composite: bool = False
    """Read the raw render layers (raw/ shards) and composite them on the fly with
    generator.compositing.compositor, new draws every epoch (render once, augment many); false: the build's
    composited shards."""
    textures: str | None = None
    """On-the-fly compositing: folder of object textures (*.png, *.jpg) for the compositor's bank."""
    skins: str | None = None
    """On-the-fly compositing: folder of skin textures in the hand mesh's UV space."""
    backgrounds: str | None = None
    """On-the-fly compositing: folder of captured RGB-D backgrounds (one sub-folder each)."""


@dataclass
class HeatmapLossConfig:
    heatmap: float = field(default=1.0, metadata=dict(min=0.0))
    """Weight of the main heatmap loss (the paper: 1.0)."""
    inter_heatmap: float = field(default=0.5, metadata=dict(min=0.0))
    """Weight of each intermediate heatmap loss at res3a, res4a, conv4e (the paper: 0.5)."""


@dataclass
class JointLossConfig(HeatmapLossConfig):
    joints: float = field(default=2500.0, metadata=dict(min=0.0))
    """Weight of the root-relative 3D joint loss, joints in metres (the paper: 2500)."""
    inter_joints: float = field(default=1250.0, metadata=dict(min=0.0))
    """Weight of each intermediate joint loss (the paper: 1250)."""


@dataclass
class OptimConfig:
    iterations: int = field(default=45000, metadata=dict(min=1))
    """Iterations of the (first) phase (the paper: 45k for both networks)."""
    batch_size: int = field(default=16, metadata=dict(min=1, max=1024))
    lr: float = field(default=0.05, metadata=dict(min=0.0))
    """Base learning rate of AdaDelta (the paper: 0.05)."""
    lr_final: float = field(default=0.000025, metadata=dict(min=0.0))
    """Rate reached at the end of training (the paper tapers 0.05 -> 0.000025)."""
    schedule: str = field(default="exp", metadata=dict(choices=("exp", "constant")))
    """`exp`: geometric taper from lr to the phase's end rate; `constant`: lr throughout."""
    rho: float = field(default=0.9, metadata=dict(min=0.0, max=1.0))
    """AdaDelta's decay ("momentum" in Caffe; the paper: 0.9)."""
    eps: float = field(default=1e-6, metadata=dict(min=0.0, max=1.0))
    weight_decay: float = field(default=0.0005, metadata=dict(min=0.0, max=1.0))
    """L2 weight decay (the paper's main text: 0.0005; its appendix says 0.005; we use 0.0005)."""


@dataclass
class Phase2Config:
    iterations: int = field(default=15000, metadata=dict(min=0))
    """JORNet's second phase, after the first (the paper: 15k more; 0 = none)."""
    lr: float = field(default=0.01, metadata=dict(min=0.0))
    """Learning rate at the start of phase 2 (the paper: 0.01); phase 1 tapers down to it."""
    inter_heatmap: float = field(default=0.1, metadata=dict(min=0.0))
    inter_joints: float = field(default=250.0, metadata=dict(min=0.0))


@dataclass
class LogConfig:
    out_dir: str = "runs/train"
    """Checkpoints (last.pt, best.pt), log.csv, TensorBoard events and config.yaml go here."""
    log_every: int = field(default=20, metadata=dict(min=1))
    val_every: int = field(default=1000, metadata=dict(min=1))
    """Validate (and keep best.pt by validation loss) every N iterations."""
    checkpoint_every: int = field(default=1000, metadata=dict(min=1))
    tensorboard: bool = True
    threads: int = field(default=0, metadata=dict(min=0, max=256))
    """torch.set_num_threads (0 = leave torch's default)."""
    device: str = "auto"
    """`auto` (cuda when available), `cpu`, `cuda`, `cuda:N`."""


@dataclass
class HALNetConfig:
    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    loss: HeatmapLossConfig = field(default_factory=HeatmapLossConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    log: LogConfig = field(default_factory=LogConfig)

    def __post_init__(self):
        if self.model.joints == "light":
            raise ConfigError("model.joints: 'light' is a JORNet variant; HALNet takes 'all' or 'root'")
        if self.data.full_frame:
            raise ConfigError("data.full_frame: only for JORNet (the single-CNN ablation)")


@dataclass
class JORNetConfig:
    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    loss: JointLossConfig = field(default_factory=JointLossConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    phase2: Phase2Config = field(default_factory=Phase2Config)
    log: LogConfig = field(default_factory=LogConfig)

    def __post_init__(self):
        if self.model.joints == "root":
            raise ConfigError("model.joints: 'root' is a HALNet variant; JORNet takes 'all' or 'light'")


CONFIGS = {"halnet": HALNetConfig, "jornet": JORNetConfig}
