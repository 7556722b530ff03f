# The hand-written dialogue policy (dialogue/policies/rules.py): first matching rule wins.
# It is the baseline for the learned policy and its fallback in states training never saw.
version: 1
rules:
  - when: {taught: true, tutor: [ask]}
    do: inform
    why: asked "what is this?" after being taught; answer with the taught label ("a lime")
  - when: {taught: true}
    do: ack
    why: the tutor taught or confirmed the label; say "okay, an apple. got it."
  - when: {tutor: [ask, polar], c_status: [0]}
    do: dont_know
    why: asked while unconfident; admit it ("I have no idea") so the tutor names it
  - when: {tutor: [ask]}
    do: polar
    why: asked while fairly confident; answer with a hedged guess ("an apple, am I right?")
  - when: {tutor: [polar]}
    do: inform
    why: asked "is this an X?"; answer with what the learner sees
  - when: {tutor: [reject]}
    do: wh
    why: the guess was rejected without a correction; "so what is it?"
  - when: {c_status: [0]}
    do: wh
    why: unconfident; ask "what is this?"
  - when: {c_status: [1], has_label: true}
    do: polar
    why: fairly confident; guess "this is an apple, right?"
  - do: wh
    why: anything else, ask
