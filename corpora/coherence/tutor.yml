# The simulated tutor's coherence (issue 18): which tutor acts may follow the dialogue so far.
#
# The n-gram tutor (dialogue/simulator.py) proposes its next turn; a turn with an act that breaks
# a rule here gets probability 0 and the coherent turns share the rest, in proportion (the
# model's choices renormalised, never rewritten). Acts of one turn are read in order, each on the
# dialogue as it stands after the ones before ("yes. bye!" may say bye because "yes" just settled
# the label). Read by dialogue/tutor_rules.py; `python -m dialogue validate` checks this file and
# every tutor turn of the corpus against it.
#
# What a rule may read (tracked over the dialogue so far, for the attributes the act is about;
# an act without a value is about all of them):
#   guess        the learner's standing guess: none | right | wrong. The learner puts one
#                forward with a value (polar, inform, ack: "is this an apple?", "okay, apple"),
#                or with a bare "yes" to the tutor's "is this an apple?"; it withdraws it by
#                asking or not knowing. A tutor's reject, or its teaching the attribute, ends it.
#   settled      the tutor has taught the attribute, or confirmed the learner's guess of it
#   closed       the learner has acknowledged the settled, right label ("okay, an apple. got it.")
#   tutor_spoke  the tutor has said something in this dialogue
#
# values: which of the named acts a rule is about: none (the act carries no value: "yes",
# "no"), right (every value it carries is the object's), wrong (some value is not). Default:
# all. A rule either forbids its acts (never: true) or allows them only_when its conditions hold.
# Silence, and teaching the right label, are always coherent: the tutor may do either at any point.
version: 1
rules:
  - id: confirm-only-a-right-guess
    acts: [ack]
    values: [none, right]
    only_when: {guess: [right]}
    why: >-
      "yes" / "good job" confirms the learner's standing guess, and only a right one; with nothing
      guessed, or just after the tutor's own "no" (which withdrew the guess), there is nothing to praise
  - id: never-confirm-a-wrong-value
    acts: [ack]
    values: [wrong]
    never: true
    why: the tutor knows the object and never says "yes, a lemon" to a lime
  - id: reject-only-a-wrong-guess
    acts: [reject]
    values: [none, wrong]
    only_when: {guess: [wrong]}
    why: >-
      "no" answers a standing wrong guess; once it has been rejected, or the label settled and
      acknowledged, there is nothing left to reject, so the tutor never corrects a label it confirmed
  - id: never-reject-the-truth
    acts: [reject]
    values: [right]
    never: true
    why: "\"it's not an apple\" about an apple is a lie"
  - id: teach-only-the-truth
    acts: [inform]
    values: [wrong]
    never: true
    why: the corpus teaches the truth (corpus.py checks it), and so does its simulator
  - id: no-questions-once-closed
    acts: [ask, polar, repeat]
    only_when: {closed: false}
    why: >-
      once the learner has acknowledged the right label the dialogue is settled; a question or
      "say that again?" would only make it say its closing words twice
  - id: greet-first
    acts: [greet]
    only_when: {tutor_spoke: false}
    why: hello opens the tutor's part of a dialogue
  - id: bye-when-settled
    acts: [bye]
    only_when: {settled: true}
    why: the tutor leaves only once the object's label is settled
