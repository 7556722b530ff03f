# Tutor utterances for the offline recogniser's test (tests/test_asr.py, benchmarks/asr.py):
# written as a tutor would say them to the robot, not copied from grammars/intents.yml.
# `acts`: what the robot should understand (text form, dialogue/acts.py); `context`: the
# learner's previous acts, where the meaning depends on them.
version: 1
utterances:
  - {text: "this is an apple", acts: "inform(obj=apple)"}
  - {text: "no, it's a lime", acts: "reject(); inform(obj=lime)"}
  - {text: "yes", acts: "ack()", context: "polar(obj=banana)"}
  - {text: "what is this", acts: "ask()"}
  - {text: "it's a stapler", acts: "inform(obj=stapler)"}
  - {text: "good job", acts: "ack()", context: "ack(obj=pear)"}
  - {text: "that is a coffee mug", acts: "inform(obj=coffee_mug)"}
  - {text: "no, that's a banana", acts: "reject(); inform(obj=banana)"}
  - {text: "this one is a pear", acts: "inform(obj=pear)"}
  - {text: "yes, that is right", acts: "ack()", context: "polar(obj=lemon)"}
  - {text: "no", acts: "reject()", context: "polar(obj=lemon)"}
  - {text: "it is a tomato", acts: "inform(obj=tomato)"}
  - {text: "this is my cell phone", acts: "inform(obj=cell_phone)"}
  - {text: "that's a flashlight", acts: "inform(obj=flashlight)"}
  - {text: "it's a toothbrush", acts: "inform(obj=toothbrush)"}
  - {text: "no, it's an onion", acts: "reject(); inform(obj=onion)"}
  - {text: "this is a keyboard", acts: "inform(obj=keyboard)"}
  - {text: "i don't know", acts: "dont_know()"}
  - {text: "that's correct", acts: "ack()", context: "polar(obj=plate)"}
  - {text: "it is a bowl", acts: "inform(obj=bowl)"}
  - {text: "this is a water bottle", acts: "inform(obj=water_bottle)"}
  - {text: "it's a calculator", acts: "inform(obj=calculator)"}
  - {text: "no, this is a peach", acts: "reject(); inform(obj=peach)"}
  - {text: "what colour is it", acts: "ask(attr=color)"}
  - {text: "it is red", acts: "inform(color=red)"}
  - {text: "this is a notebook", acts: "inform(obj=notebook)"}
  - {text: "that is a sponge", acts: "inform(obj=sponge)"}
  - {text: "it's a comb", acts: "inform(obj=comb)"}
  - {text: "is this a lemon", acts: "polar(obj=lemon)"}
  - {text: "well done", acts: "ack()", context: "ack(obj=comb)"}
  - {text: "this is a light bulb", acts: "inform(obj=lightbulb)"}
  - {text: "no, it's a potato", acts: "reject(); inform(obj=potato)"}
  - {text: "hello robot", acts: "greet()"}
  - {text: "it's a camera", acts: "inform(obj=camera)"}
  - {text: "that's a plate", acts: "inform(obj=plate)"}
  - {text: "this is a pair of scissors", acts: "inform(obj=scissors)"}
  - {text: "no, that is a marker", acts: "reject(); inform(obj=marker)"}
  - {text: "it is a soda can", acts: "inform(obj=soda_can)"}
  - {text: "this is a cereal box", acts: "inform(obj=cereal_box)"}
  - {text: "it's a mushroom", acts: "inform(obj=mushroom)"}
  - {text: "that is a garlic", acts: "inform(obj=garlic)"}
  - {text: "this is a hand towel", acts: "inform(obj=hand_towel)"}
  - {text: "it is a ball", acts: "inform(obj=ball)"}
  - {text: "goodbye", acts: "bye()"}
  - {text: "it's a glue stick", acts: "inform(obj=glue_stick)"}
  - {text: "no, it's a lemon", acts: "reject(); inform(obj=lemon)"}
  - {text: "this is a pitcher", acts: "inform(obj=pitcher)"}
  - {text: "it's a binder", acts: "inform(obj=binder)"}
