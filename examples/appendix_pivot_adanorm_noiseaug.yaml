# The appendix's alternatives to a curriculum on pivot, in simulation (Table "Pivot task training and testing
# performance"): FACTR vs adaptive layer norm on the action tokens conditioned on force (AdaNorm) vs Gaussian
# noise on the images (NoiseAug), all with force input, identical hyperparameters and seed.
#
#   factr experiment examples/appendix_pivot_adanorm_noiseaug.yaml --preset cpu
#
# `base`, the FACTR method and the presets equal examples/experiment_pivot.yaml's, so with
# `--out runs/experiment_pivot` the runner reuses that experiment's dataset and FACTR checkpoint and results
# (it reuses a result only when its config fingerprint matches) and trains only AdaNorm and NoiseAug.
#
# NoiseAug as in the paper ("10 data augmentation experiments varying noise probabilities and noise levels ...
# the best of these"): ten (probability, level) candidates, each trained and evaluated on pivot's `val` objects
# only; the best on val (ties: the one listed first, i.e. the milder noise) is the one evaluated on train and
# test and reported. The report lists every candidate's val number and the pick (also in
# <out>/noiseaug/selection.json); the test objects never enter the choice. Ten trainings: on 2 CPU cores the
# cpu preset takes hours; `--methods NoiseAug` runs that row alone.
title: "Pivot in simulation: FACTR vs AdaNorm vs NoiseAug"
output_dir: runs/appendix_pivot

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
  eval: {object_sets: [train, test], episodes: 10, plot_episodes: [0]}

methods:
  - label: FACTR
    set:
      train.curriculum:
        operator: {type: blur, space: latent}
        scheduler: {type: linear, sigma0: 5.0, warmup_steps: 1000}
    presets:
      cpu: {train.curriculum.scheduler.warmup_steps: 100}
  - label: AdaNorm
    set: {train.policy.force_conditioning: adanorm}
  - label: NoiseAug
    # Gaussian noise of std `level` on the 0..1 pixels, added to a sample's images with `probability`: three
    # probabilities x three levels from barely visible (0.05) to heavy (0.2), and the extreme (always, 0.4) at
    # which vision is mostly gone; listed mildest first, so a tie goes to the milder noise. p50_l10 is the one
    # setting this file ran before candidates existed.
    candidates:
      - {name: p25_l05, set: {train.policy.noise_aug: {probability: 0.25, level: 0.05}}}
      - {name: p50_l05, set: {train.policy.noise_aug: {probability: 0.5, level: 0.05}}}
      - {name: p75_l05, set: {train.policy.noise_aug: {probability: 0.75, level: 0.05}}}
      - {name: p25_l10, set: {train.policy.noise_aug: {probability: 0.25, level: 0.1}}}
      - {name: p50_l10, set: {train.policy.noise_aug: {probability: 0.5, level: 0.1}}}
      - {name: p75_l10, set: {train.policy.noise_aug: {probability: 0.75, level: 0.1}}}
      - {name: p25_l20, set: {train.policy.noise_aug: {probability: 0.25, level: 0.2}}}
      - {name: p50_l20, set: {train.policy.noise_aug: {probability: 0.5, level: 0.2}}}
      - {name: p75_l20, set: {train.policy.noise_aug: {probability: 0.75, level: 0.2}}}
      - {name: p100_l40, set: {train.policy.noise_aug: {probability: 1.0, level: 0.4}}}
    # chosen on pivot's val objects (never reported), by success rate, a tie to the first listed
    select: {objects: val, by: success, ties: first}

evals:
  - name: main
    title: Success per object
    set: {}
tables: {main: [rates, success]}

presets:
  gpu:
    train.device: cuda
    train.num_workers: 4
    # The paper's encoder is a pretrained ViT-B/16 (Soup-1M); give its local checkpoint file with
    #   --set base.train.policy.vision.pretrained=/path/to/vit_b16.pth
    # Without it the ViT trains from scratch, unlike the paper (`factr validate` and the report say so).
  cpu:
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
    eval.episodes: 5
