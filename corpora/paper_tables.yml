# The example dialogues printed in the paper (Vanzo et al., AAMAS 2018), verbatim:
# Table 1 (tutor and learner initiative) and Table 2 (unconfident and confident
# learner against the simulated tutor). Format: corpora/README.md.
version: 1
dialogues:
  - id: table1a-tutor-initiative-shampoo
    truth: {obj: shampoo}
    initiative: tutor
    learner_confidence: low
    turns:
      - T: what is this object?
        acts: ask()
      - L: I have no idea.
        acts: dont_know()
      - T: a shampoo bottle.
        acts: inform(obj=shampoo)
      - L: okay, shampoo bottle.
        acts: ack(obj=shampoo)
      - T: good job.
        acts: ack()

  - id: table1b-learner-initiative-apple
    truth: {obj: apple}
    initiative: learner
    learner_confidence: high
    turns:
      - L: a shampoo bottle, am I right?
        acts: polar(obj=shampoo)
      - T: no, it is not.
        acts: reject()
      - L: so what is it?
        acts: ask()
      - T: an apple.
        acts: inform(obj=apple)
      - L: okay, got it.
        acts: ack()

  - id: table2a-low-confidence-apple
    truth: {obj: apple}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this object called?
        acts: ask()
      - T: an apple
        acts: inform(obj=apple)
      - L: okay, apple
        acts: ack(obj=apple)
      - T: good job.
        acts: ack()

  - id: table2b-high-confidence-stapler
    truth: {obj: stapler}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is a shampoo, right?
        acts: polar(obj=shampoo)
      - T: no, it is not shampoo, it is a stapler.
        acts: reject(obj=shampoo); inform(obj=stapler)
      - L: okay, got it.
        acts: ack()
