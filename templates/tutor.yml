# What the simulated tutor says for each of its acts (the user simulator predicts acts,
# then says them through these). Format: templates/README.md.
version: 1
speaker: tutor
smoothing: 0.5
templates:
  inform(obj):
    - this is {obj:a}
    - "{obj:a}"
    - it's {obj:a}
    - it is {obj:a}
    - that's {obj:a}
    - this one is {obj:a}
    - "{obj:a}."
  inform(color):
    - it's {color}
    - it is {color}
    - "{color}"
  inform(shape):
    - it's {shape}
    - it is {shape}
    - "{shape}"
  ack():
    - yes
    - good job.
    - correct!
    - that's right, well done
    - great
    - well done
    - yes it is
    - good
    - perfect
  ack(obj):
    - yes, it is {obj:a}.
    - yes, {obj:a}
  ack(color):
    - yes, it's {color}
  ack(shape):
    - yes, it's {shape}
  reject():
    - no, it is not.
    - "no"
    - nope
  reject(obj):
    - it's not {obj:a}
    - no, it is not {obj:a}
  reject(color):
    - it's not {color}
  reject(shape):
    - it's not {shape}
  reject(); inform(obj):
    - no, it's {obj:a}
    - no, that's {obj:a}
  reject(); inform(color):
    - no, it's {color}
  reject(); inform(shape):
    - no, it's {shape}
  reject(obj); inform(obj):
    - no, it is not {obj}, it is {obj:a}.
  ask():
    - what is this object?
    - what's this?
    - do you know what this is?
    - can you tell me what this is?
  ask(attr=color):
    - what colour is it?
  ask(attr=shape):
    - what shape is it?
  polar(obj):
    - is this {obj:a}?
    - is it {obj:a}?
  polar(color):
    - is it {color}?
  polar(shape):
    - is it {shape}?
  dont_know():
    - I don't know either
  greet():
    - hello robot
    - hi there
  bye():
    - bye
  repeat():
    - sorry, what did you say?
