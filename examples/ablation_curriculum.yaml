# The paper's curriculum ablation (Table "Curriculum ablation") on pivot, in simulation: pixel vs latent space x
# Gaussian blur vs downsampling x the schedulers (constant = the fixed-scale baseline, linear, cosine,
# exponential, step). As in the paper only the test objects are evaluated.
#
#   factr experiment examples/ablation_curriculum.yaml --preset cpu
#   factr experiment examples/ablation_curriculum.yaml --preset gpu
#
# sigma0 is in the operator's units: blur = Gaussian std (pixels / features), downsample = max-pool kernel size.
# The dataset is shared with examples/experiment_pivot_regime.yaml (same record.root, camera and preset values).
#
# The 21st row is the adaptive scheduler (plugins/curricula/factr_curriculum: sigma decays fast while the force
# token holds at least `target_attention` of the decoder's cross-attention, and never more slowly than the linear
# schedule), run on FACTR's operator (latent blur) only; its other cells show — (not run).
#
# One command regenerates the table: rerunning it reuses every finished cell (a training whose config fingerprint
# matches its DONE.json, an evaluation whose results.json was made with the same config and checkpoint) and runs
# only what is missing or changed, so cells can be added (or a killed run continued) without redoing the others.
# Every cell shows k/n with its Wilson 95 % interval. `--seeds 0,1,2` repeats the whole table per seed and pools.
title: "Curriculum ablation on pivot (simulation)"
output_dir: runs/ablation_curriculum

# The simulated leader runs in `kinematic` mode: it reads exactly the operator's targets while the FACTR control
# law still runs on it (its torques are logged); docs/RESULTS.md was measured this way. `mode: dynamic` (servo
# dynamics + the operator's spring-damper hand, so force feedback pushes back) also records pivot demonstrations,
# but only about half of the scripted attempts succeed (16 of 32 in the quickstart) and recording takes longer.
base:
  seed: 0
  task: {type: pivot}
  arms:
    - name: arm
      leader: {type: sim, mode: kinematic}
      follower: {type: mujoco, arm: panda}
      torque_terms: [{type: gravity}, {type: null_space}, {type: force_feedback}, {type: friction},
                     {type: joint_limits}]
  # `side`, not `front`: pivot's front camera cannot see the object behind the wall (docs/RESULTS.md, item 6;
  # the tables made before session 6 used front). The dataset is the one examples/experiment_pivot_regime.yaml
  # records under the same preset (same root, camera, episodes, fps): pass it with --dataset to share it.
  cameras:
    - {type: mujoco, name: side, width: 224, height: 224}
  teleop: {rate_hz: 500, live: false}
  record: {root: data/pivot_side, episodes: 50, fps: 30, object_set: train}
  train:
    policy: {type: act, preset: paper, use_force: true}
    steps: 20000
    batch_size: 128
    warmup_steps: 500
    val_fraction: 0.1
    checkpoint_every: 5000
  eval: {object_sets: [test], episodes: 5, plot_episodes: []}

grid:
  set: test
  corner: scheduler
  rows: [Constant, Linear, Cosine, Exp, Step, Adaptive]
  cols: [pixel / blur, pixel / downsample, latent / blur, latent / downsample]
tables: {main: grid}

methods:
  - label: Constant pixel/blur
    row: Constant
    col: pixel / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "constant", "sigma0": 5.0}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 3.0}}
  - label: Constant pixel/downsample
    row: Constant
    col: pixel / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "pixel"}, "scheduler": {"type": "constant", "sigma0": 8.0}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 4.0}}
  - label: Constant latent/blur
    row: Constant
    col: latent / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "latent"}, "scheduler": {"type": "constant", "sigma0": 5.0}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 5.0}}
  - label: Constant latent/downsample
    row: Constant
    col: latent / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "latent"}, "scheduler": {"type": "constant", "sigma0": 8.0}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 8.0}}
  - label: Linear pixel/blur
    row: Linear
    col: pixel / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "linear", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 3.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Linear pixel/downsample
    row: Linear
    col: pixel / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "pixel"}, "scheduler": {"type": "linear", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 4.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Linear latent/blur
    row: Linear
    col: latent / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "latent"}, "scheduler": {"type": "linear", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 5.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Linear latent/downsample
    row: Linear
    col: latent / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "latent"}, "scheduler": {"type": "linear", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 8.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Cosine pixel/blur
    row: Cosine
    col: pixel / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "cosine", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 3.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Cosine pixel/downsample
    row: Cosine
    col: pixel / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "pixel"}, "scheduler": {"type": "cosine", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 4.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Cosine latent/blur
    row: Cosine
    col: latent / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "latent"}, "scheduler": {"type": "cosine", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 5.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Cosine latent/downsample
    row: Cosine
    col: latent / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "latent"}, "scheduler": {"type": "cosine", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 8.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Exp pixel/blur
    row: Exp
    col: pixel / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "exponential", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 3.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Exp pixel/downsample
    row: Exp
    col: pixel / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "pixel"}, "scheduler": {"type": "exponential", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 4.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Exp latent/blur
    row: Exp
    col: latent / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "latent"}, "scheduler": {"type": "exponential", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 5.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Exp latent/downsample
    row: Exp
    col: latent / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "latent"}, "scheduler": {"type": "exponential", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 8.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Step pixel/blur
    row: Step
    col: pixel / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "step", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 3.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Step pixel/downsample
    row: Step
    col: pixel / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "pixel"}, "scheduler": {"type": "step", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 4.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Step latent/blur
    row: Step
    col: latent / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "latent"}, "scheduler": {"type": "step", "sigma0": 5.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 5.0, "train.curriculum.scheduler.warmup_steps": 100}}
  - label: Step latent/downsample
    row: Step
    col: latent / downsample
    set: {train.curriculum: {"operator": {"type": "downsample", "space": "latent"}, "scheduler": {"type": "step", "sigma0": 8.0, "warmup_steps": 1000}}}
    presets: {cpu: {"train.curriculum.scheduler.sigma0": 8.0, "train.curriculum.scheduler.warmup_steps": 100}}
  # 21st row: sigma follows the measured force attention (the share of the first decoder layer's cross-attention
  # on the force token, fed to the scheduler by the trainer) instead of the step count
  - label: Adaptive latent/blur
    row: Adaptive
    col: latent / blur
    set: {train.curriculum: {"operator": {"type": "blur", "space": "latent"}, "scheduler": {"type": "adaptive", "signal": "force_attention", "sigma0": 5.0, "warmup_steps": 1000, "target_attention": 0.3}}}
    presets: {cpu: {"train.curriculum.scheduler.warmup_steps": 100}}

presets:
  gpu:
    train.device: cuda
    train.num_workers: 4
    # The paper's encoder is a pretrained ViT-B/16 (Soup-1M); give its local checkpoint file with
    #   --set base.train.policy.vision.pretrained=/path/to/vit_b16.pth
    # Without it the ViT trains from scratch, unlike the paper (`factr validate` and the report say so).
  cpu:
    # 20 trainings: on 2 CPU cores this is hours even at this size; run it on a GPU for real numbers.
    cameras: [{type: mujoco, name: side, width: 96, height: 96}]
    record.episodes: 20
    record.fps: 10
    train.policy: {type: act, preset: cpu, use_force: true, chunk_size: 10,
                   vision: {type: vit, size: tiny, depth: 2, image_size: 96, tokens: patch}}
    train.steps: 1500
    train.batch_size: 32
    train.warmup_steps: 50
    train.val_fraction: 0.0
    train.checkpoint_every: 500
    eval.episodes: 2
