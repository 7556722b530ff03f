# Hand-written dialogues about object categories: both initiatives, unconfident
# (WH-question) and confident (polar guess) learners, right and wrong guesses,
# corrections, don't-know, listening, greetings, repeats. Format: corpora/README.md.
version: 1
dialogues:
  - id: hw-tutor-teaches-mug
    truth: {obj: coffee_mug, color: white}
    initiative: tutor
    learner_confidence: low
    turns:
      - T: hello robot
        acts: greet()
      - L: ""
        acts: listen()
      - T: this is a mug
        acts: inform(obj=coffee_mug)
      - L: okay, a coffee mug. got it.
        acts: ack(obj=coffee_mug)
      - T: great
        acts: ack()

  - id: hw-tutor-quiz-banana-right
    truth: {obj: banana, color: yellow}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: do you know what this is?
        acts: ask()
      - L: it is a banana.
        acts: inform(obj=banana)
      - T: that's right, well done
        acts: ack()

  - id: hw-tutor-quiz-peach-wrong
    truth: {obj: peach}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: what's this?
        acts: ask()
      - L: I think it is an orange.
        acts: inform(obj=orange)
      - T: no, that's a peach
        acts: reject(); inform(obj=peach)
      - L: okay, peach.
        acts: ack(obj=peach)

  - id: hw-tutor-quiz-unknown
    truth: {obj: stapler}
    initiative: tutor
    learner_confidence: low
    turns:
      - T: can you tell me what this is?
        acts: ask()
      - L: sorry, I don't know.
        acts: dont_know()
      - T: it's a stapler
        acts: inform(obj=stapler)
      - L: okay, a stapler.
        acts: ack(obj=stapler)
      - T: good
        acts: ack()

  - id: hw-tutor-polar-quiz-lemon
    truth: {obj: lemon, color: yellow}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: is this a lemon?
        acts: polar(obj=lemon)
      - L: yes, it is a lemon.
        acts: ack(obj=lemon)
      - T: correct!
        acts: ack()

  - id: hw-tutor-polar-quiz-lime-no
    truth: {obj: lime, color: green}
    initiative: tutor
    learner_confidence: high
    turns:
      - T: is it a lemon?
        acts: polar(obj=lemon)
      - L: no, it is not.
        acts: reject()
      - T: that's right, it's a lime
        acts: ack(obj=lime)
      - L: okay, lime.
        acts: ack(obj=lime)

  - id: hw-learner-wh-scissors
    truth: {obj: scissors}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: a pair of scissors
        acts: inform(obj=scissors)
      - L: okay, scissors. got it.
        acts: ack(obj=scissors)
      - T: perfect
        acts: ack()

  - id: hw-learner-wh-phone
    truth: {obj: cell_phone, color: black}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this object?
        acts: ask()
      - T: that's my mobile phone
        acts: inform(obj=cell_phone)
      - L: okay, cell phone.
        acts: ack(obj=cell_phone)

  - id: hw-learner-wh-soda
    truth: {obj: soda_can, color: red}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this called?
        acts: ask()
      - T: it's a can of soda
        acts: inform(obj=soda_can)
      - L: okay, a soda can.
        acts: ack(obj=soda_can)
      - T: yes
        acts: ack()

  - id: hw-learner-polar-right-apple
    truth: {obj: apple, color: red, shape: round}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is an apple, right?
        acts: polar(obj=apple)
      - T: yes
        acts: ack()
      - L: okay, got it.
        acts: ack()

  - id: hw-learner-polar-right-stapler
    truth: {obj: stapler}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a stapler?
        acts: polar(obj=stapler)
      - T: yes it is
        acts: ack()
      - L: great, a stapler.
        acts: ack(obj=stapler)

  - id: hw-learner-polar-wrong-correction-lime
    truth: {obj: lime, color: green}
    initiative: learner
    learner_confidence: high
    turns:
      - L: this is a lemon, right?
        acts: polar(obj=lemon)
      - T: no, it's a lime
        acts: reject(); inform(obj=lime)
      - L: okay, lime. got it.
        acts: ack(obj=lime)

  - id: hw-learner-polar-wrong-negation-toothpaste
    truth: {obj: toothpaste}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a shampoo?
        acts: polar(obj=shampoo)
      - T: it's not a shampoo
        acts: reject(obj=shampoo)
      - L: so what is it?
        acts: ask()
      - T: toothpaste
        acts: inform(obj=toothpaste)
      - L: okay, toothpaste.
        acts: ack(obj=toothpaste)

  - id: hw-learner-polar-wrong-plain-no
    truth: {obj: pear, color: green}
    initiative: learner
    learner_confidence: high
    turns:
      - L: an apple, am I right?
        acts: polar(obj=apple)
      - T: nope
        acts: reject()
      - L: then what is it?
        acts: ask()
      - T: it's a pear
        acts: inform(obj=pear)
      - L: okay, got it.
        acts: ack()
      - T: well done
        acts: ack()

  - id: hw-learner-dont-know-then-listen
    truth: {obj: flashlight}
    initiative: learner
    learner_confidence: low
    turns:
      - L: I don't know what this is.
        acts: dont_know()
      - T: this is a torch
        acts: inform(obj=flashlight)
      - L: okay, a flashlight.
        acts: ack(obj=flashlight)

  - id: hw-learner-listen-tutor-teaches
    truth: {obj: keyboard, color: black}
    initiative: tutor
    learner_confidence: low
    turns:
      - L: ""
        acts: listen()
      - T: this one is a keyboard
        acts: inform(obj=keyboard)
      - L: okay, keyboard.
        acts: ack(obj=keyboard)

  - id: hw-learner-repeat-asked
    truth: {obj: calculator}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this?
        acts: ask()
      - T: it is a calculator
        acts: inform(obj=calculator)
      - L: sorry, can you say that again?
        acts: repeat()
      - T: a calculator
        acts: inform(obj=calculator)
      - L: okay, a calculator.
        acts: ack(obj=calculator)

  - id: hw-tutor-repeat-asked
    truth: {obj: notebook}
    initiative: learner
    learner_confidence: high
    turns:
      - L: is this a binder?
        acts: polar(obj=binder)
      - T: sorry, what did you say?
        acts: repeat()
      - L: this is a binder, right?
        acts: polar(obj=binder)
      - T: no, it's a notebook
        acts: reject(); inform(obj=notebook)
      - L: okay, notebook.
        acts: ack(obj=notebook)

  - id: hw-new-category-kettle
    truth: {obj: kettle}
    initiative: learner
    learner_confidence: low
    turns:
      - L: what is this object?
        acts: ask()
      - T: this is a kettle
        acts: inform(obj=kettle)
      - L: okay, a kettle.
        acts: ack(obj=kettle)

  - id: hw-greet-bye-bowl
    truth: {obj: bowl, color: blue}
    initiative: tutor
    learner_confidence: low
    turns:
      - T: hi there
        acts: greet()
      - L: hello!
        acts: greet()
      - T: look, this is a bowl
        acts: inform(obj=bowl)
      - L: okay, a bowl.
        acts: ack(obj=bowl)
      - T: bye
        acts: bye()
      - L: goodbye.
        acts: bye()
