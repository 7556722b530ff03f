# Input of corpora/generate.py: the dialogue flows (act sequences) of the generated corpus
# and the objects they are about. The words come from templates/, drawn with the phrasing
# frequencies of the hand-written corpus files (so those files set the style and this file
# sets the dialogue mix). Rerun `python corpora/generate.py` after editing.
version: 1
seed: 2018
# Dialogues per object and flow are drawn: each object gets `dialogues_per_object`
# dialogues, flows picked with probability proportional to `weight`.
dialogues_per_object: 7
# Chance that a dialogue opens with greetings / closes with goodbyes.
greet_probability: 0.08
bye_probability: 0.06

# Variables in flows: $obj (the truth), $wrong (another category), $color and $shape (the
# truth's), $wrong_color, $wrong_shape. A turn is `T: acts` or `L: acts`; a turn given as a
# list is a choice, one drawn per dialogue (`~` = skip the turn); a list that starts with
# `"@same"` takes the same choice as the list before it in the flow (an answer that must fit
# the question: a right guess confirmed, a wrong one corrected).
flows:
  # -------- learner initiative, unconfident: WH-question (Table 2a)
  - name: learner-wh
    initiative: learner
    confidence: low
    weight: 6
    turns:
      - L: ask()
      - T: inform(obj=$obj)
      - L: [ack(obj=$obj), ack(obj=$obj), ack()]
      - T: [ack(), ~]
  - name: learner-dont-know
    initiative: learner
    confidence: low
    weight: 2
    turns:
      - L: dont_know()
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
  - name: learner-listens
    initiative: tutor
    confidence: low
    weight: 2
    turns:
      - L: listen()
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
  - name: learner-wh-repeat
    initiative: learner
    confidence: low
    weight: 1
    turns:
      - L: ask()
      - T: inform(obj=$obj)
      - L: repeat()
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
  # -------- learner initiative, confident: polar guess (Table 1b, Table 2b)
  - name: learner-polar-right
    initiative: learner
    confidence: high
    weight: 6
    turns:
      - L: polar(obj=$obj)
      - T: [ack(), ack(), ack(obj=$obj)]
      - L: [ack(), ack(obj=$obj), ~]
  - name: learner-polar-wrong-corrected
    initiative: learner
    confidence: high
    weight: 4
    turns:
      - L: polar(obj=$wrong)
      - T: ["reject(); inform(obj=$obj)", "reject(obj=$wrong); inform(obj=$obj)"]
      - L: [ack(obj=$obj), ack()]
      - T: [ack(), ~, ~]
  - name: learner-polar-wrong-then-ask
    initiative: learner
    confidence: high
    weight: 3
    turns:
      - L: polar(obj=$wrong)
      - T: [reject(), reject(obj=$wrong)]
      - L: ask()
      - T: inform(obj=$obj)
      - L: [ack(), ack(obj=$obj)]
  # -------- tutor initiative (Table 1a)
  - name: tutor-teaches
    initiative: tutor
    confidence: null
    weight: 3
    turns:
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
      - T: [ack(), ~, ~]
  - name: tutor-asks-learner-unsure
    initiative: tutor
    confidence: low
    weight: 3
    turns:
      - T: ask()
      - L: dont_know()
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
      - T: [ack(), ~]
  - name: tutor-asks-learner-right
    initiative: tutor
    confidence: high
    weight: 2
    turns:
      - T: ask()
      - L: inform(obj=$obj)
      - T: [ack(), ack(obj=$obj)]
  - name: tutor-asks-learner-wrong
    initiative: tutor
    confidence: high
    weight: 2
    turns:
      - T: ask()
      - L: inform(obj=$wrong)
      - T: ["reject(); inform(obj=$obj)", "reject(obj=$wrong); inform(obj=$obj)"]
      - L: ack(obj=$obj)
  - name: tutor-quiz-yes
    initiative: tutor
    confidence: high
    weight: 1
    turns:
      - T: polar(obj=$obj)
      - L: ack(obj=$obj)
      - T: ack()
  - name: tutor-quiz-no
    initiative: tutor
    confidence: high
    weight: 1
    turns:
      - T: polar(obj=$wrong)
      - L: reject()
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
  # -------- colours and shapes
  - name: colour-asked-after-label
    initiative: learner
    confidence: low
    weight: 2
    needs: [color]
    turns:
      - L: ask()
      - T: inform(obj=$obj)
      - L: "ack(obj=$obj); ask(attr=color)"
      - T: inform(color=$color)
      - L: ack(color=$color)
  - name: colour-guessed
    initiative: learner
    confidence: high
    weight: 2
    needs: [color]
    turns:
      - L: polar(obj=$obj)
      - T: ack()
      - L: [polar(color=$color), polar(color=$wrong_color)]
      - T: ["@same", ack(color=$color), "reject(); inform(color=$color)"]
      - L: [ack(color=$color), ack()]
  - name: shape-asked
    initiative: learner
    confidence: low
    weight: 1
    needs: [shape]
    turns:
      - L: polar(obj=$obj)
      - T: ack()
      - L: ask(attr=shape)
      - T: inform(shape=$shape)
      - L: ack(shape=$shape)
  - name: tutor-asks-colour
    initiative: tutor
    confidence: low
    weight: 1
    needs: [color]
    turns:
      - T: inform(obj=$obj)
      - L: ack(obj=$obj)
      - T: ask(attr=color)
      - L: [inform(color=$color), dont_know(attr=color)]
      - T: [ack(), inform(color=$color)]

# The objects: every Washington RGB-D category, with plausible colours and shapes (one is
# drawn per dialogue), and a few categories outside the vocabulary (new labels).
objects:
  apple: {color: [red, green, yellow], shape: [round]}
  ball: {color: [blue, red, white, yellow], shape: [round]}
  banana: {color: [yellow, green], shape: [long]}
  bell_pepper: {color: [red, green, yellow, orange]}
  binder: {color: [black, blue, red, white], shape: [rectangular]}
  bowl: {color: [white, blue, red], shape: [round]}
  calculator: {color: [black, grey], shape: [rectangular]}
  camera: {color: [black, grey]}
  cap: {color: [blue, black, red, white]}
  cell_phone: {color: [black, grey, white], shape: [rectangular]}
  cereal_box: {color: [red, yellow, blue], shape: [rectangular]}
  coffee_mug: {color: [white, black, blue, red], shape: [cylindrical]}
  comb: {color: [black, brown, pink], shape: [long, flat]}
  dry_battery: {color: [black, yellow, grey], shape: [cylindrical]}
  flashlight: {color: [black, grey, red], shape: [cylindrical, long]}
  food_bag: {color: [red, yellow, blue, green]}
  food_box: {color: [red, yellow, blue, orange], shape: [rectangular]}
  food_can: {color: [red, grey, green], shape: [cylindrical]}
  food_cup: {color: [white, pink, yellow], shape: [round, cylindrical]}
  food_jar: {color: [red, orange, white], shape: [cylindrical]}
  garlic: {color: [white], shape: [round]}
  glue_stick: {color: [white, purple, red], shape: [cylindrical]}
  greens: {color: [green]}
  hand_towel: {color: [white, blue, pink, grey], shape: [rectangular, flat]}
  instant_noodles: {color: [red, yellow, orange]}
  keyboard: {color: [black, white, grey], shape: [rectangular, flat]}
  kleenex: {color: [white, blue, green], shape: [rectangular]}
  lemon: {color: [yellow], shape: [oval]}
  lightbulb: {color: [white, yellow], shape: [round]}
  lime: {color: [green], shape: [round, oval]}
  marker: {color: [black, blue, red, green], shape: [cylindrical, long]}
  mushroom: {color: [brown, white], shape: [round]}
  notebook: {color: [blue, red, black, green], shape: [rectangular, flat]}
  onion: {color: [brown, purple, white], shape: [round]}
  orange: {color: [orange], shape: [round]}
  peach: {color: [orange, pink, yellow], shape: [round]}
  pear: {color: [green, yellow, brown]}
  pitcher: {color: [white, blue, grey]}
  plate: {color: [white, blue], shape: [round, flat]}
  pliers: {color: [red, blue, black, grey]}
  potato: {color: [brown, yellow], shape: [oval]}
  rubber_eraser: {color: [pink, white], shape: [rectangular]}
  scissors: {color: [black, red, blue, orange]}
  shampoo: {color: [blue, white, green, purple]}
  soda_can: {color: [red, grey, green, blue], shape: [cylindrical]}
  sponge: {color: [yellow, green, blue], shape: [rectangular]}
  stapler: {color: [black, red, grey]}
  tomato: {color: [red, orange], shape: [round]}
  toothbrush: {color: [blue, white, green, pink], shape: [long]}
  toothpaste: {color: [white, blue, red], shape: [long]}
  water_bottle: {color: [blue, white, grey, green], shape: [cylindrical]}
  # Outside the vocabulary: the robot must learn labels nobody listed.
  kettle: {color: [white, grey, black]}
  teapot: {color: [white, brown, blue], shape: [round]}
  remote_control: {color: [black, grey], shape: [rectangular, long]}
  headphones: {color: [black, white, red]}
  wallet: {color: [brown, black], shape: [rectangular, flat]}
