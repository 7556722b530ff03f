# Hand-written dialogues that teach colours and shapes besides the category
# (the paper's future work; what the BURCHAK corpus teaches). Format: corpora/README.md.
version: 1
dialogues:
  - id: hw-colour-wh-apple
    truth: {obj: apple, color: red, shape: round}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: an apple
        acts: inform(obj=apple)
      - L: okay, apple. what colour is it?
        acts: ack(obj=apple); ask(attr=color)
      - T: it's red
        acts: inform(color=red)
      - L: okay, red.
        acts: ack(color=red)

  - id: hw-colour-orange-is-a-colour
    truth: {obj: bell_pepper, color: orange}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this object?
        acts: ask()
      - T: a pepper
        acts: inform(obj=bell_pepper)
      - L: and what colour is it?
        acts: ask(attr=color)
      - T: orange
        acts: inform(color=orange)
      - L: okay, orange.
        acts: ack(color=orange)

  - id: hw-orange-is-a-fruit
    truth: {obj: orange, color: orange, shape: round}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: an orange
        acts: inform(obj=orange)
      - L: okay, an orange.
        acts: ack(obj=orange)

  - id: hw-colour-polar-right
    truth: {obj: banana, color: yellow}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a banana?
        acts: polar(obj=banana)
      - T: yes
        acts: ack()
      - L: is it yellow?
        acts: polar(color=yellow)
      - T: yes, it's yellow
        acts: ack(color=yellow)
      - L: okay, got it.
        acts: ack()

  - id: hw-colour-polar-wrong
    truth: {obj: lime, color: green}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is a lime, right?
        acts: polar(obj=lime)
      - T: correct
        acts: ack()
      - L: is it yellow?
        acts: polar(color=yellow)
      - T: no, it's green
        acts: reject(); inform(color=green)
      - L: okay, green.
        acts: ack(color=green)

  - id: hw-shape-wh-plate
    truth: {obj: plate, color: white, shape: round}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: a plate. it is white and round
        acts: inform(obj=plate, color=white, shape=round)
      - L: okay, a white round plate.
        acts: ack(obj=plate, color=white, shape=round)

  - id: hw-shape-asked-after-yes
    truth: {obj: cereal_box, color: red, shape: rectangular}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a cereal box?
        acts: polar(obj=cereal_box)
      - T: yes. and the shape?
        acts: ack(); ask(attr=shape)
      - L: it's rectangular.
        acts: inform(shape=rectangular)
      - T: good job
        acts: ack()

  - id: hw-tutor-asks-colour-learner-unsure
    truth: {obj: sponge, color: yellow, shape: rectangular}
    initiative: tutor
    learner_confidence: low
    turns:
      - T: this is a sponge
        acts: inform(obj=sponge)
      - L: okay, a sponge.
        acts: ack(obj=sponge)
      - T: what colour is it?
        acts: ask(attr=color)
      - L: I don't know the colour.
        acts: dont_know(attr=color)
      - T: it is yellow
        acts: inform(color=yellow)
      - L: okay, yellow.
        acts: ack(color=yellow)

  - id: hw-tutor-asks-shape
    truth: {obj: ball, color: blue, shape: round}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: what shape is this ball?
        acts: ask(attr=shape)
      - L: it is round.
        acts: inform(shape=round)
      - T: yes, well done
        acts: ack()

  - id: hw-colour-correction-two-values
    truth: {obj: water_bottle, color: blue, shape: cylindrical}
    initiative: learner
    learner_confidence: high
    turns:
      - L: a water bottle, am I right?
        acts: polar(obj=water_bottle)
      - T: yes, a blue bottle of water
        acts: ack(obj=water_bottle, color=blue)
      - L: what shape is it?
        acts: ask(attr=shape)
      - T: cylindrical
        acts: inform(shape=cylindrical)
      - L: okay, cylindrical.
        acts: ack(shape=cylindrical)
