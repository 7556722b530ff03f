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
    - very good
    - exactly
    - yep
    - yes, you got it
    - yes, well done
    - yes thats right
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
    - nope, guess again
  inform(obj); ask(attr=color):
    - here is {obj:a}. what colour is it?
    - this is {obj:a}. what colour is it?
  inform(obj); ask(attr=shape):
    - this is {obj:a}. what shape is it?
  inform(obj, color):
    - this is {obj:a}, {color:a} one
    - it's {obj:a}. it is {color}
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
    - no, it is {obj:a}
    - no its {obj:a}
  reject(); inform(color):
    - no, it's {color}
  reject(); inform(shape):
    - no, it's {shape}
  reject(obj); inform(obj):
    - no, it is not {obj}, it is {obj:a}.
    - not {obj:a}, it's {obj:a}
    - it isn't {obj:a}, it's {obj:a}
  ask():
    - what do you think this is?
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
    - good morning robot
  bye():
    - bye
    - that's all for today, bye
  repeat():
    - sorry, what did you say?
    - pardon?
