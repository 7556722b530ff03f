# The learner's coherence rules (issue 18, item 2), read by dialogue.policies.control.action_mask:
# actions the learner never takes, whatever decides (the learned table, the rules, training's
# exploring). They are rules of the dialogue, not a policy: each removes an act that does not fit
# what the tutor's last turn, as heard, asked of the learner; every other choice is learned.
version: 1
not_an_answer:
  # kind of question in the tutor's turn (dialogue.policies.control.question_kind) -> learner actions
  # that do not answer it. "okay" (ack) answers "is this a lime?" but not "what is this?":
  # measured, a table that could acknowledge a misheard "what shape is it? it's a lime" after
  # being taught did so in rare act combinations, at 3x the rules' penalties (issue 18).
  # Neither silence (listen) nor a question back (wh) answers a question: measured, tables free to
  # do so listened to, or asked "what is this?" back to, "is this a lemon?" at confidence under
  # 0.5 in rare states, for the 5 of an unanswered question.
  wh: [ack, listen, wh]
  polar: [listen, wh]
# Offer again the label the tutor's last turn rejected ("this is a lemon, right?" "no." "a lemon,
# right?")? A learner that follows the dialogue takes the "no" as said (it may ask, listen, or say
# it does not know); measured: a table free to re-guess did so after a plain "no" at confidence
# 0.5-1, 0.07-0.13 R_glob below the rules at WER 0.1 in that regime (issue 18). A turn that also
# asks something ("no. is it a lemon?") is answered as the question kind above allows.
repeat_rejected_guess: false
