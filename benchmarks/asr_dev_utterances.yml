# The recogniser's DEV set (benchmarks/asr.py --set dev): tutor utterances to tune
# dialogue/asr.py on, so that tests/asr_utterances.yml (the reported set) stays untouched
# by tuning. Written as a tutor would talk to the robot, in new wording and mostly other
# objects than the reported set, without reading grammars/intents.yml or its examples.
# Same format as tests/asr_utterances.yml: `acts` is what the robot should understand,
# `context` the learner's previous acts where the meaning depends on them.
version: 1
utterances:
  - {text: "this one is a mug", acts: "inform(obj=coffee_mug)"}
  - {text: "it is a pear", acts: "inform(obj=pear)"}
  - {text: "here we have a potato", acts: "inform(obj=potato)"}
  - {text: "that is my phone", acts: "inform(obj=cell_phone)"}
  - {text: "this is called a stapler", acts: "inform(obj=stapler)"}
  - {text: "it's a tube of toothpaste", acts: "inform(obj=toothpaste)"}
  - {text: "this is a box of tissues", acts: "inform(obj=kleenex)"}
  - {text: "that one is a sponge", acts: "inform(obj=sponge)"}
  - {text: "it's a jar of jam", acts: "inform(obj=food_jar)"}
  - {text: "this is a bag of chips", acts: "inform(obj=food_bag)"}
  - {text: "that's a tennis ball", acts: "inform(obj=ball)"}
  - {text: "we call this a notepad", acts: "inform(obj=notebook)"}
  - {text: "this is a torch", acts: "inform(obj=flashlight)"}
  - {text: "that is a baseball cap", acts: "inform(obj=cap)"}
  - {text: "it's a computer keyboard", acts: "inform(obj=keyboard)"}
  - {text: "that's a bulb", acts: "inform(obj=lightbulb)"}
  - {text: "it is a pair of pliers", acts: "inform(obj=pliers)"}
  - {text: "this is an eraser", acts: "inform(obj=rubber_eraser)"}
  - {text: "that's a shampoo bottle", acts: "inform(obj=shampoo)"}
  - {text: "it's a can of soda", acts: "inform(obj=soda_can)"}
  - {text: "this is a digital camera", acts: "inform(obj=camera)"}
  - {text: "this is a dish", acts: "inform(obj=plate)"}
  - {text: "this is a jug", acts: "inform(obj=pitcher)"}
  - {text: "it's some garlic", acts: "inform(obj=garlic)"}
  - {text: "this is a cereal bowl", acts: "inform(obj=bowl)"}
  - {text: "this is a pocket calculator", acts: "inform(obj=calculator)"}
  - {text: "it's a marker pen", acts: "inform(obj=marker)"}
  - {text: "this is a ring binder", acts: "inform(obj=binder)"}
  - {text: "that's a cherry tomato", acts: "inform(obj=tomato)"}
  - {text: "it's a mandarin", acts: "inform(obj=orange)"}
  - {text: "this one is a bell pepper", acts: "inform(obj=bell_pepper)"}
  - {text: "these are instant noodles", acts: "inform(obj=instant_noodles)"}
  - {text: "that's a bottle of water", acts: "inform(obj=water_bottle)"}
  - {text: "it's a towel", acts: "inform(obj=hand_towel)"}
  - {text: "this is a hair comb", acts: "inform(obj=comb)"}
  - {text: "it's a battery", acts: "inform(obj=dry_battery)"}
  - {text: "these are mushrooms", acts: "inform(obj=mushroom)"}
  - {text: "this is a lettuce", acts: "inform(obj=greens)"}
  - {text: "this is a tin of food", acts: "inform(obj=food_can)"}
  - {text: "no, it's an apple", acts: "reject(); inform(obj=apple)"}
  - {text: "nope, that's a lemon", acts: "reject(); inform(obj=lemon)"}
  - {text: "no, this is a cup", acts: "reject(); inform(obj=coffee_mug)"}
  - {text: "wrong, it's a pear", acts: "reject(); inform(obj=pear)"}
  - {text: "no no, it's a glue stick", acts: "reject(); inform(obj=glue_stick)"}
  - {text: "no, that one is a ball", acts: "reject(); inform(obj=ball)"}
  - {text: "nope", acts: "reject()", context: "polar(obj=apple)"}
  - {text: "no, that's wrong", acts: "reject()", context: "polar(obj=lime)"}
  - {text: "that's not right", acts: "reject()", context: "polar(obj=onion)"}
  - {text: "yeah", acts: "ack()", context: "polar(obj=orange)"}
  - {text: "yes, that's it", acts: "ack()", context: "polar(obj=bowl)"}
  - {text: "correct", acts: "ack()", context: "polar(obj=camera)"}
  - {text: "great job", acts: "ack()", context: "ack(obj=marker)"}
  - {text: "you got it", acts: "ack()", context: "polar(obj=sponge)"}
  - {text: "exactly right", acts: "ack()", context: "polar(obj=binder)"}
  - {text: "what's this", acts: "ask()"}
  - {text: "what shape is it", acts: "ask(attr=shape)"}
  - {text: "what is the colour of this", acts: "ask(attr=color)"}
  - {text: "is it a banana", acts: "polar(obj=banana)"}
  - {text: "is this an orange", acts: "polar(obj=orange)"}
  - {text: "it's yellow", acts: "inform(color=yellow)"}
  - {text: "the colour is green", acts: "inform(color=green)"}
  - {text: "it is round", acts: "inform(shape=round)"}
  - {text: "i'm not sure", acts: "dont_know()"}
  - {text: "no idea", acts: "dont_know()"}
  - {text: "hi there", acts: "greet()"}
  - {text: "bye bye", acts: "bye()"}
  - {text: "see you later", acts: "bye()"}
  - {text: "say that again", acts: "repeat()"}
  - {text: "sorry, what did you say", acts: "repeat()"}
