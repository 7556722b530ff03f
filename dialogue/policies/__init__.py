"""The learner's two decisions: when to trust its eyes, and what to say.

* :mod:`dialogue.policies.sarsa`: tabular SARSA and readable Q-table files;
* :mod:`dialogue.policies.threshold`: the adaptive-threshold MDP's policies, FT, RT and RLT;
* :mod:`dialogue.policies.control`: the dialogue-control MDP (state key, actions,
  penalties) and the learned dialogue policy;
* :mod:`dialogue.policies.rules`: the hand-written dialogue policy, read from YAML.
"""
