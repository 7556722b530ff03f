# The paper's settings (Vanzo et al., AAMAS 2018), written out in full.
# Every key is optional: a config file only needs the values it changes.
# Load with: python -m dialogue --config config/paper.yaml <verb> ...
seed: 0
costs:          # tutoring cost per tutor turn (section 4.1)
  inform: 5.0
  ack: 0.5
  reject: 0.5
  correction: 5.0
threshold:      # adaptive confidence threshold (section 3.3.1)
  initial: 1.0
  minimum: 0.9
  maximum: 1.0
  step: 0.02
  fixed: 1.0
  setting: RLT
  cost_weight: 1.0        # RLT reward: rescaled Acc_loc x (1 - cost share); 0 = the printed accuracy-only reward
  state: [curThreshold, levelRel, confidence]  # the printed state is [curThreshold, levelRel]; confidence met more of the claim (docs/experiment-batched); known, step also possible
  learning_rate_decay: 0.005  # the threshold MDP's SARSA alpha decay (ours)
  discount: 0.5               # the threshold MDP's SARSA discount (ours; the paper names 1 for the dialogue MDP only)
dialogue:       # dialogue-control MDP (section 3.3.2)
  unconfident_below: 0.5
  max_turns: 10
  attributes: [obj]
  success_reward: 10.0    # the 10 of R_glob = 10 - Cost - Penal
  penalty_unanswered: 5.0
  penalty_incoherent: 2.0
  penalty_wild_guess: 2.0
  min_visits: 10          # version 1 (SARSA) tables: fewer training visits, the rules decide
  min_advantage: 0.5      # version 1 tables: the learned action must beat the rules' by this much
sarsa:          # both policies (section 3.3)
  epsilon: 0.1
  discount: 1.0
  learning_rate: 0.1
  learning_rate_decay: 0.0
  epsilon_decay: 1.0
  initial_q: 0.0
simulator:      # n-gram simulated tutor (section 4.3)
  order: 3
  asr_noise: 0.0
  asr_deletion_share: 0.5
  held_out: 0.2
protocol:       # the experiment (section 5)
  train_classes: 10
  train_instances: 48
  train_bin_size: 8
  episodes: 5000
  test_classes: 25
  test_instances: 143
  test_bin_size: 9
  folds: 10
  repeats: 2
  episode_batch: 4        # training episodes played from one snapshot of the tables, in parallel (ours; 1 = plain SARSA)
soinn:          # LB-SOINN (section 3.2; shared/research/soinn.md)
  lambda: 200
  age_max: 50
  c1: 0.001
  c2: 1.0
  eta: 1.001
  load_ratio: 3.0
  threshold_scale: 1.5  # novelty test: D > 1.5 x a winner's threshold makes a node (ours; 1 = ESOINN: ~80% of views kept at d = 1280; vision/soinn.py, Q14)
  denoise: true         # ESOINN's denoising, never below min_class_nodes per class (vision/soinn.py, Q7)
  load_balance: true
  min_class_nodes: 3
  distance_floor: 1.0e-12
  batch_size: 256
  decision: confidence  # one image: eq. (1)'s most confident class (the paper); 'nearest' classifies better, trusts worse (vision/soinn.py)
  unknown_beyond: 4.5   # a view whose cosine distance to its nearest node is > 4.5 x the mean at which learned inputs arrived votes for nothing; an object half that far is unknown (ours; null: off, the paper; vision/soinn.py, Q13)
  class_nodes: 2        # eq. (1) averages 1/D over each class's 2 nodes nearest the image (ours; null: all the class's nodes, the paper; vision/soinn.py, Q15)
features:       # CNN features (section 3.1)
  backbone: efficientnet-lite0
  image_size: 224
  batch_size: 4
  threads: 2
  channels_last: true
  precision: auto         # bfloat16 only where the CPU has it natively and it measured faster, else float32
  runtime: auto           # the fastest of torch / onnxruntime / openvino, measured once per CPU
  input_mean: [127.0, 127.0, 127.0]
  input_std: [128.0, 128.0, 128.0]
  normals_blur: 7
dataset:        # view sampling (section 4.2)
  images_per_object: 120
  learn_fraction: 0.5
  test_fraction: 0.25
  world_seed: 0
  sampling_seed: 0
  world_workers: 0
asr:            # speech input (ours; the paper's tablet used Google's recogniser)
  min_confidence: 0.3     # an n-best understanding less confident than this is not understood: it teaches nothing (benchmarks/asr.py)
server:         # python -m dialogue serve (ours)
  lessons_behind: 64      # lessons the memory file may lag (kept in session.json, learned again on load)
  checkpoint_idle_s: 1.0  # idle seconds after which they are written to the memory file
  gather_ms: 2.0          # an open batch waits this long for a connected client's request (clients talking at once share it)
  gather_max_ms: 25.0     # the longest a batch stays open for such waits
paths:
  grammars: grammars
  templates: templates
  corpora: corpora
  policies: policies
  data: data
  cache: .cache
  memory: memory
