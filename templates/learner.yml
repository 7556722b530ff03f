# What the robot (the learner) says for each of its acts. Format: templates/README.md.
# Keys are act signatures (acts with their values left out); the NLG picks a template with
# probability proportional to how often the corpus says it that way.
version: 1
speaker: learner
smoothing: 0.5
templates:
  ask():
    - what is this object?
    - what is this?
    - what is this object called?
    - so what is it?
    - {say: what is it then?, after: [reject, dont_know]}   # only once the tutor said no
    - {say: then what is it?, after: [reject, dont_know]}
    - what is this called?
    - what do you call this?
    - can you tell me what this is?
  ask(attr=color):
    - what colour is it?
    - and what colour is it?
    - what colour is this?
    - what is its colour?
  ask(attr=shape):
    - what shape is it?
    - what shape is this?
    - and what shape is it?
    - what is its shape?
  polar(obj):
    - is this {obj:a}?
    - this is {obj:a}, right?
    - "{obj:a}, am I right?"
    - is it {obj:a}?
    - I think this is {obj:a}, am I right?
    - could this be {obj:a}?
  polar(color):
    - is it {color}?
    - is this {color}?
    - it is {color}, right?
  polar(shape):
    - is it {shape}?
    - is this {shape}?
    - it is {shape}, right?
  dont_know():
    - I have no idea.
    - I don't know.
    - sorry, I don't know.
    - I don't know what this is.
    - I'm not sure.
  dont_know(attr=color):
    - I don't know the colour.
    - I don't know its colour.
  dont_know(attr=shape):
    - I don't know the shape.
    - I don't know its shape.
  ack():
    - okay, got it.
    - okay.
    - got it.
    - great.
  ack(obj):
    - okay, {obj}.
    - okay, {obj:a}.
    - okay, {obj}. got it.
    - okay, {obj:a}. got it.
    - great, {obj:a}.
    - yes, it is {obj:a}.
  ack(obj, color):
    - okay, {color} {obj}.
  ack(obj, color, shape):
    - okay, {color} {shape} {obj}.
  ack(obj); ask(attr=color):
    - okay, {obj}. what colour is it?
    - okay, {obj}. and what colour is it?
    - okay, {obj}. got it. what colour is it?
    - okay, {obj:a}. got it. and what colour is it?
    - okay, {obj}. what is its colour?
  ack(obj); ask(attr=shape):
    - okay, {obj}. what shape is it?
    - okay, {obj}. and what shape is it?
  ack(color):
    - okay, {color}.
    - okay, it is {color}.
  ack(shape):
    - okay, {shape}.
    - okay, it is {shape}.
  inform(obj):
    - it is {obj:a}.
    - I think it is {obj:a}.
    - this is {obj:a}.
  inform(color):
    - it is {color}.
    - I think it is {color}.
  inform(shape):
    - it is {shape}.
    - it's {shape}.
    - I think it is {shape}.
  listen():
    - ""
  greet():
    - hello!
    - hi!
  bye():
    - goodbye.
    - bye!
  repeat():
    - sorry, can you say that again?
    - pardon?
  reject():
    - no, it is not.
    - no.
