# Hand-written dialogues in many voices: chatty and terse tutors, ASR-like lower-case
# input, typos, new categories, colours and shapes. Format: corpora/README.md.
version: 1
dialogues:
  - id: var-chatty-tutor-mug
    truth: {obj: coffee_mug, color: blue, shape: cylindrical}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: good morning robot
        acts: greet()
      - L: hello!
        acts: greet()
      - T: okay so this one here is my coffee cup
        acts: inform(obj=coffee_mug)
      - L: okay, coffee mug.
        acts: ack(obj=coffee_mug)
      - T: it's blue, by the way
        acts: inform(color=blue)
      - L: okay, blue.
        acts: ack(color=blue)

  - id: var-terse-tutor-lemon
    truth: {obj: lemon, color: yellow}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: lemon
        acts: inform(obj=lemon)
      - L: okay, a lemon. got it.
        acts: ack(obj=lemon)

  - id: var-asr-lowercase-stapler
    truth: {obj: stapler, color: black}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a stapler?
        acts: polar(obj=stapler)
      - T: yes thats right
        acts: ack()
      - L: okay, got it.
        acts: ack()

  - id: var-typo-scissors
    truth: {obj: scissors}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this object?
        acts: ask()
      - T: its a pair of sissors
        acts: inform(obj=scissors)
      - L: okay, scissors.
        acts: ack(obj=scissors)

  - id: var-typo-calculator
    truth: {obj: calculator, color: grey, shape: rectangular}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is a keyboard, right?
        acts: polar(obj=keyboard)
      - T: no its a calculater
        acts: reject(); inform(obj=calculator)
      - L: okay, a calculator.
        acts: ack(obj=calculator)

  - id: var-correction-tomato
    truth: {obj: tomato, color: red, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is it an apple?
        acts: polar(obj=apple)
      - T: not an apple, it's a tomato
        acts: reject(obj=apple); inform(obj=tomato)
      - L: okay, tomato.
        acts: ack(obj=tomato)
      - T: very good
        acts: ack()

  - id: var-wrong-then-dont-know
    truth: {obj: garlic, color: white, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: I think this is an onion, am I right?
        acts: polar(obj=onion)
      - T: nope, guess again
        acts: reject()
      - L: I'm not sure.
        acts: dont_know()
      - T: it's garlic
        acts: inform(obj=garlic)
      - L: okay, garlic. got it.
        acts: ack(obj=garlic)

  - id: var-new-category-remote
    truth: {obj: remote_control, color: black}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this called?
        acts: ask()
      - T: that's a remote control
        acts: inform(obj=remote_control)
      - L: okay, a remote control.
        acts: ack(obj=remote_control)
      - T: well done
        acts: ack()

  - id: var-new-category-teapot-bare
    truth: {obj: teapot, color: white}
    initiative: learner
    learner_confidence: low
    turns:
      - L: so what is it?
        acts: ask()
      - T: teapot
        acts: inform(obj=teapot)
      - L: okay, teapot.
        acts: ack(obj=teapot)

  - id: var-tutor-quiz-phone
    truth: {obj: cell_phone, color: black, shape: rectangular}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: do you know what this is?
        acts: ask()
      - L: it is a cell phone.
        acts: inform(obj=cell_phone)
      - T: yes, you got it
        acts: ack()

  - id: var-tutor-quiz-wrong-cap
    truth: {obj: cap, color: red}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: what do you think this is?
        acts: ask()
      - L: I think it is a bowl.
        acts: inform(obj=bowl)
      - T: no, that's a cap
        acts: reject(); inform(obj=cap)
      - L: okay, a cap.
        acts: ack(obj=cap)

  - id: var-tutor-polar-quiz-pear
    truth: {obj: pear, color: green}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: is this a pear?
        acts: polar(obj=pear)
      - L: yes, it is a pear.
        acts: ack(obj=pear)
      - T: exactly
        acts: ack()

  - id: var-repeat-then-correction
    truth: {obj: sponge, color: yellow, shape: rectangular}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a kleenex?
        acts: polar(obj=kleenex)
      - T: pardon?
        acts: repeat()
      - L: is this a kleenex?
        acts: polar(obj=kleenex)
      - T: no, it is a sponge
        acts: reject(); inform(obj=sponge)
      - L: okay, sponge.
        acts: ack(obj=sponge)

  - id: var-colour-orange-answer
    truth: {obj: food_jar, color: orange}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: a jar of food
        acts: inform(obj=food_jar)
      - L: okay, food jar. what colour is it?
        acts: ack(obj=food_jar); ask(attr=color)
      - T: orange
        acts: inform(color=orange)
      - L: okay, orange.
        acts: ack(color=orange)

  - id: var-colour-red-one
    truth: {obj: ball, color: red, shape: round}
    initiative: tutor
    learner_confidence: null
    turns:
      - T: this is a ball, a red one
        acts: inform(obj=ball, color=red)
      - L: okay, a red ball.
        acts: ack(obj=ball, color=red)

  - id: var-colour-tutor-asks-wrong
    truth: {obj: banana, color: yellow, shape: long}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: here is a banana. what colour is it?
        acts: inform(obj=banana); ask(attr=color)
      - L: it is green.
        acts: inform(color=green)
      - T: no, it's yellow
        acts: reject(); inform(color=yellow)
      - L: okay, yellow.
        acts: ack(color=yellow)

  - id: var-shape-guess-right
    truth: {obj: plate, color: white, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is a plate, right?
        acts: polar(obj=plate)
      - T: correct
        acts: ack()
      - L: is it round?
        acts: polar(shape=round)
      - T: yes, it's round
        acts: ack(shape=round)
      - L: okay, got it.
        acts: ack()

  - id: var-shape-learner-unsure
    truth: {obj: notebook, color: blue, shape: rectangular}
    initiative: tutor
    learner_confidence: low
    turns:
      - T: this is a notebook. what shape is it?
        acts: inform(obj=notebook); ask(attr=shape)
      - L: I don't know the shape.
        acts: dont_know(attr=shape)
      - T: it's rectangular
        acts: inform(shape=rectangular)
      - L: okay, rectangular.
        acts: ack(shape=rectangular)

  - id: var-listen-twice
    truth: {obj: potato, color: brown, shape: oval}
    initiative: tutor
    learner_confidence: low
    turns:
      - L: ""
        acts: listen()
      - T: hi there
        acts: greet()
      - L: ""
        acts: listen()
      - T: this is a potato
        acts: inform(obj=potato)
      - L: okay, a potato.
        acts: ack(obj=potato)

  - id: var-negation-with-label
    truth: {obj: marker, color: black, shape: cylindrical}
    initiative: learner
    learner_confidence: high
    turns:
      - L: a glue stick, am I right?
        acts: polar(obj=glue_stick)
      - T: it isn't a glue stick, it's a marker
        acts: reject(obj=glue_stick); inform(obj=marker)
      - L: okay, marker.
        acts: ack(obj=marker)

  - id: var-fillers-peach
    truth: {obj: peach, color: orange, shape: round}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: um it's uh a peach
        acts: inform(obj=peach)
      - L: okay, a peach.
        acts: ack(obj=peach)
      - T: yep
        acts: ack()

  - id: var-dont-know-bottle
    truth: {obj: water_bottle, color: blue, shape: cylindrical}
    initiative: learner
    learner_confidence: low
    turns:
      - L: I don't know what this is.
        acts: dont_know()
      - T: oh, that's a water bottle
        acts: inform(obj=water_bottle)
      - L: okay, a water bottle.
        acts: ack(obj=water_bottle)

  - id: var-goodbye-noodles
    truth: {obj: instant_noodles, color: red}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a food box?
        acts: polar(obj=food_box)
      - T: no, it's a packet of noodles
        acts: reject(); inform(obj=instant_noodles)
      - L: okay, instant noodles.
        acts: ack(obj=instant_noodles)
      - T: that's all for today, bye
        acts: bye()
      - L: bye!
        acts: bye()

  - id: var-mushroom-wh
    truth: {obj: mushroom, color: brown, shape: round}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this object called?
        acts: ask()
      - T: it's called a mushroom
        acts: inform(obj=mushroom)
      - L: okay, mushroom. got it.
        acts: ack(obj=mushroom)

  - id: var-lightbulb-guess
    truth: {obj: lightbulb, color: white, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a lightbulb?
        acts: polar(obj=lightbulb)
      - T: yes, a light bulb
        acts: ack(obj=lightbulb)
      - L: okay, got it.
        acts: ack()

  - id: var-towel-wrong-twice
    truth: {obj: hand_towel, color: white}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is a sponge, right?
        acts: polar(obj=sponge)
      - T: no
        acts: reject()
      - L: is it a kleenex?
        acts: polar(obj=kleenex)
      - T: no, it's a hand towel
        acts: reject(); inform(obj=hand_towel)
      - L: okay, a hand towel.
        acts: ack(obj=hand_towel)
