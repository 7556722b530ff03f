# Hand-written dialogues in the voice of real tutors (issue 14): elliptical and attribute
# questions, bare feedback, feedback on one attribute of a guess, invitations to try again,
# either-or questions, naming frames that are not labels. Format: corpora/README.md.
version: 1
dialogues:
  - id: rt-colour-question-would-you-say
    truth: {obj: apple, color: red}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: this is an apple. which colour would you say it is?
        acts: inform(obj=apple); ask(attr=color)
      - L: it's red.
        acts: inform(color=red)
      - T: right
        acts: ack()

  - id: rt-bare-colour-question
    truth: {obj: ball, color: blue}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: this is a ball
        acts: inform(obj=ball)
      - L: okay, ball.
        acts: ack(obj=ball)
      - T: colour?
        acts: ask(attr=color)
      - L: it's blue.
        acts: inform(color=blue)
      - T: yay!
        acts: ack()

  - id: rt-and-this-one
    truth: {obj: banana}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: and this one?
        acts: ask()
      - L: it's a banana.
        acts: inform(obj=banana)
      - T: yep
        acts: ack()

  - id: rt-what-can-you-see
    truth: {obj: stapler}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: what can you see here?
        acts: ask()
      - L: I don't know.
        acts: dont_know()
      - T: it's known as a stapler
        acts: inform(obj=stapler)
      - L: okay, stapler.
        acts: ack(obj=stapler)

  - id: rt-wrong-colour
    truth: {obj: pear, color: green}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a pear?
        acts: polar(obj=pear)
      - T: exactly
        acts: ack()
      - L: is it yellow?
        acts: polar(color=yellow)
      - T: wrong colour
        acts: reject(color=yellow)
      - L: what colour is it?
        acts: ask(attr=color)
      - T: the colour is known as green
        acts: inform(color=green)
      - L: okay, green.
        acts: ack(color=green)

  - id: rt-right-colour
    truth: {obj: lemon, color: yellow}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a lemon?
        acts: polar(obj=lemon)
      - T: ok
        acts: ack()
      - L: is it yellow?
        acts: polar(color=yellow)
      - T: the colour is right
        acts: ack(color=yellow)

  - id: rt-shape-is-wrong
    truth: {obj: plate, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a plate?
        acts: polar(obj=plate)
      - T: correct
        acts: ack()
      - L: is it square?
        acts: polar(shape=square)
      - T: the shape is wrong
        acts: reject(shape=square)
      - L: what shape is it?
        acts: ask(attr=shape)
      - T: it is still a circle
        acts: inform(shape=round)
      - L: okay, round.
        acts: ack(shape=round)

  - id: rt-once-more
    truth: {obj: calculator}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: what's that then?
        acts: ask()
      - L: is it a keyboard?
        acts: polar(obj=keyboard)
      - T: no, have another go
        acts: reject()
      - L: is it a calculator?
        acts: polar(obj=calculator)
      - T: yay
        acts: ack()

  - id: rt-try-again-repeat
    truth: {obj: mushroom}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: this is a mushroom
        acts: inform(obj=mushroom)
      - L: what is this?
        acts: ask()
      - T: once more?
        acts: repeat()
      - L: what is this?
        acts: ask()
      - T: a mushroom
        acts: inform(obj=mushroom)
      - L: okay, mushroom.
        acts: ack(obj=mushroom)

  - id: rt-lime-or-lemon
    truth: {obj: lime}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: is it a lime or a lemon?
        acts: ask()
      - L: it's a lime.
        acts: inform(obj=lime)
      - T: yep
        acts: ack()

  - id: rt-can-you-see-the-mug
    truth: {obj: coffee_mug}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: can you see the mug?
        acts: polar(obj=coffee_mug)
      - L: yes.
        acts: ack()
      - T: that's a mug not a cup
        acts: inform(obj=coffee_mug)
      - L: okay, coffee mug.
        acts: ack(obj=coffee_mug)

  - id: rt-shape-question-after-ack
    truth: {obj: bowl, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a bowl?
        acts: polar(obj=bowl)
      - T: exactly!
        acts: ack()
      - L: okay, bowl.
        acts: ack(obj=bowl)
      - T: how about its shape?
        acts: ask(attr=shape)
      - L: it's round.
        acts: inform(shape=round)
      - T: okay
        acts: ack()

  - id: rt-yes-and-the-colour
    truth: {obj: tomato, color: red}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a tomato?
        acts: polar(obj=tomato)
      - T: yes, and the colour is red
        acts: ack(color=red)
      - L: okay, red.
        acts: ack(color=red)

  - id: rt-right-and-the-shape
    truth: {obj: ball, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a ball?
        acts: polar(obj=ball)
      - T: right, and the shape is round
        acts: ack(shape=round)
      - L: okay, round.
        acts: ack(shape=round)
