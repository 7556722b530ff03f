# Intent patterns: which words make which dialogue acts. Format: grammars/README.md.
#
# Patterns are matched against the cleaned sentence (lower case, contractions expanded,
# fillers dropped; see language.yml), left to right: at each word the longest matching
# pattern wins, and words no pattern covers are skipped. Syntax:
#   word          that word            (a|b c)    one of the alternatives
#   [a b]         optional words       {value}    a value phrase of any attribute
#   {obj} {color} {shape}  a value of that attribute      {attr}  an attribute's name
# `acts` is what a match yields; {value} there stands for every attribute=value the phrase
# names ("a red apple" gives obj=apple, color=red). Flags: `whole: true` - the pattern must
# cover its whole sentence; `start: true` - it must start the sentence; `after: [acts]` - only
# when the other speaker's previous turn had one of these acts; `labels: known` - unknown
# words are not a label here; `labels: after_question` - only right after a question or guess.
# `family` names a group of intents; `python -m dialogue validate` reports how many patterns and
# corpus turns each family has. Act forms beyond name() / name({value}) / name(attr={attr}):
# ack(attr={attr}) / reject(attr={attr}) - a verdict on the value the other speaker guessed for
# that attribute ("the colour is right"); ask(attr={value}) - a question about the attribute of
# the value phrase ("is it red or green?" asks for the colour).
version: 1
intents:
  # ------------------------------------------------------------------ teaching: inform
  - acts: inform({value})
    patterns:
      - (this|that|it|here) [(one|thing|object|item)] (is|was) [(called|named)] {value}
      - (this|that) [(one|thing|object|item)] (right here|here|over here|right there|there) (is|was) {value}
      - (this|that|it) is (also|again|still|another|just another) {value}
      - (this|that|it) is {value} (right here|over here|here|right there|over there|there)
      - (our|the|my) (next|first|last|new) (object|thing|item|one) is {value}
      - (the|my) (next|first|last|new) one is {value}
      - (i|we|you|people) (would|could|can|might|usually|often) call (it|this|that) {value}
      - (the|this|that) (object|thing|item) (here|there) is {value}
      - (the|this|that|my) (object|thing|item) is [(called|named)] {value}
      - (this|that|it|these|those) [(one|thing|object|item)] (are|looks like|seems to be|must be|should be|might be|could be|would be) {value}
      - (this|that|it) is (actually|really|probably|definitely|obviously|just|simply|clearly) {value}
      - (here is|there is|here we have|we have|you have|i have|i got|you see|this here is) {value}
      - (we|people|you|i) (call|name) (this|it|that) {value}
      - (this|it|that) is what (we|you|people) call {value}
      - (its|the) (name|category) is {value}
      - (this|it|that) is called {value}
      - (call|name) (this|it) {value}
      - (try|look at|meet|take|check out|say hello to) {value}
      - i (think|guess|believe|would say|bet) [that] [(it|this|that)] [(is|was|are)] {value}
      - (it is|this is|that is) (probably|likely|maybe|perhaps) {value}
      - (maybe|probably|perhaps) [(it is|this is)] {value}
      - (it is|this is|that is) {value} (this time|now|instead)
      - it is {value} in (colour|color)
      - (its|the) (colour|color|shape) is {value}
      - (and|so|now|then) (its|the) (colour|color|shape) is {value}
      - "[(and|so|now|then)] (its|the) (colour|color|shape) of (it|this|that|the object|the thing) [(one|object|thing|item)] is {value}"
      - (it|this|that) has (the|a) (colour|color|shape) [of] {value}
      - (it|this|that) has {value} (colour|color|shape)
      - the answer is {value}
      - (learn|remember) (this|that|it) [is] [as] {value}
      - this one {value}
  # "it's known as a triangle": the frame names the value; "known" is never a label.
  - acts: inform({value})
    family: not_labels
    patterns:
      - (this|that|it) [(one|thing|object|item)] (is|was) [(also|usually|commonly|generally|often|sometimes|normally)] (known|referred to) as {value}
      - (its|the) (colour|color|shape|name) is [(usually|commonly|generally|often)] (known|referred to) as {value}
      - (we|people|you|i) (know|refer to) (it|this|that) as {value}
  - acts: inform({value})
    whole: true
    patterns:
      - (a|an|the|my|some) {value}
      - (a|an|the|my|some) {value} (this time|instead)
  - acts: inform({value})
    whole: true
    labels: after_question
    patterns:
      - "{value}"
  - acts: inform({value})
    labels: known
    patterns:
      - "{value}"

  # ------------------------------------------------------------------ confirming: ack
  - acts: ack()
    patterns:
      - (yes|yeah|yep|yup|aye|affirmative|indeed|exactly|precisely|absolutely|correct|true)
      - (that is|it is|you are|this is|thats) (right|correct|true|it|true|the one|spot on|exactly right)
      - (you|u) (got it|got that|nailed it|are right|are correct)
      - (yes|yeah) (it is|that is|you are|it was|it does|you did)
      - (yes|yeah) [(it|this|that)] (is|was) [(right|correct)]
      - (that is|it is|this is) (good|fine|great|okay|perfect|excellent|nice|all right)
      - (no problem|no worries|never mind|do not worry|not to worry|that is okay|that is fine|it is okay|it is fine)
      - (good|great|nice|excellent) (job|work|one|guess)
      - (well done|bravo|bingo|that is it|spot on|of course|sure|sure thing|sure is|certainly|definitely|that is the one|you got it|got it|i got it|i see|understood|noted|thanks|thank you|thank you very much)
      - (very|really) (good|well)
      - (yes|yeah) (very|really) good
      - (correct|right) answer
      - (it is|that is|you are) (exactly|absolutely|totally|perfectly) (right|correct)
      - (okay|good|great) (got it|i see|understood|noted|thanks)
      - i (understand|see|get it|got it|will remember|remember)
      - (will|i will) (remember|do)
      - you are (a|so) (smart|clever|good)
      - good (robot|boy|girl)

  - acts: ack()
    whole: true
    patterns:
      - (it is|that is|you are|it was|it does|you did|this is it)
  # Said alone, these confirm whatever came before, even when nothing did; "okay" opening a
  # longer turn ("OK. This is a bell pepper.") is a discourse marker.
  - acts: ack()
    alone: true
    family: bare_feedback
    patterns:
      - (okay|all right|alright)
  - acts: ack()
    whole: true
    family: bare_feedback
    patterns:
      - (right|yay|yippee|hooray|woohoo|cool|super|sweet|awesome|nice|great|good|lovely|close enough)
  - acts: ack()
    family: bare_feedback
    patterns:
      - (yay|yippee|hooray|woohoo|close enough)
  # "okay and it's a cylinder", "right, and the shape is round": feedback, then teaching.
  - acts: ack(); inform({value})
    start: true
    family: teaching_after_feedback
    patterns:
      - (okay|all right|right) [,] and (it|this|that) (is|has) [(the|a)] [(colour|color|shape)] {value}
      - (okay|all right|right) [,] and (its|the) (colour|color|shape) is {value}
  # "okay", "right" confirm what was just said; opening a turn they are discourse markers
  # ("right, so this is a mug").
  - acts: ack()
    after: [inform, polar, reject, dont_know, ask, repeat]
    patterns:
      - (okay|all right|right)
  - acts: ack()
    start: true
    patterns:
      - (good|great|nice|excellent|perfect|brilliant|awesome|wonderful|fantastic|super|cool|lovely|fine|splendid)

  # ------------------------------------------------------------------ rejecting: reject
  - acts: reject()
    patterns:
      - (no|nope|nah|wrong|incorrect|negative|false)
      - (that is|it is|this is|you are) (wrong|incorrect|not right|not correct|not it|not true|false|mistaken)
      - (no|nope) (it|this|that) (is not|is not it|is not right|was not|does not)
      - (it|this|that) is not
      - (not|no) (really|quite|exactly|at all|correct|right|even close)
      - not (this|that) (one|time)
      - (wrong|bad) (guess|answer)
      - (sorry|afraid) not
      - (i am afraid|unfortunately) (not|no|that is wrong|you are wrong)
      - (nice|good) try
      - (that is|it is) a (no|wrong guess)
      - of course not
  - acts: reject()
    whole: true
    patterns:
      - not [(it|that|this|this one|that one)]
  # "nearly", "close": part of the guess is wrong (per attribute, when the turn says which).
  - acts: reject()
    family: attribute_feedback
    patterns:
      - (nearly|almost|close|half right|partly right|partially right|nearly right|almost right|so close|very close|close but no|not exactly|half of it)
  - acts: reject({value})
    patterns:
      - (it|this|that) (is not|is no|was not|can not be|could not be) [(really|actually|exactly)] {value}
      - (it|this|that) is not called {value}
      - not {value}
      - (no|nope) not {value}
      - (it is|this is|that is) not (a|an) {value}
      - (it|this) does not look like {value}
      - there is no {value}
      - "{value} (is wrong|is not right|is incorrect|is not correct|is not it)"
      - (no|nope) [(it|this|that)] (is not|was not|is no) [(really|actually|exactly)] {value}
      - (that|it) is (wrong|not right) (it|this|that) is not {value}
      - (its|the) (colour|color|shape) (is not|was not) [(really|actually|exactly)] {value}

  # ------------------------------------------------------------------ verdicts per attribute
  # After "is it a red square?": "the colour is right" is ack(color=red), "wrong shape"
  # reject(shape=square) (the guessed value; a bare act when nothing was guessed).
  - acts: ack(attr={attr})
    family: attribute_feedback
    patterns:
      - (the|its|your) {attr} is (right|correct|fine|good|okay|spot on|perfect|true|ok)
      - (the|its|your) {attr} (right|correct|fine|good|okay|yes)
      - (right|correct|good|the right|the correct|same) {attr}
      - "{attr} (right|correct|yes|is right|is correct|fine|good|okay|ok|is fine|is good)"
      - you (got|have) the {attr} (right|correct)
  - acts: reject(attr={attr})
    family: attribute_feedback
    patterns:
      - (the|its|your) {attr} is (wrong|not right|not correct|incorrect|off|not|false|not it)
      - (the|its|your) {attr} (wrong|no|not|not right|is not)
      - (wrong|incorrect|the wrong|bad|not the right) {attr}
      - "{attr} (wrong|no|not|is wrong|is not|is not right|incorrect|is incorrect)"
      - you (got|have) the {attr} wrong

  # ------------------------------------------------------------------ questions: ask
  - acts: ask()
    patterns:
      - what is (this|that|it) [(object|thing|item|one|again)]
      - what was (this|it) [again]
      - what (is|are) (this|that|it|these|those) [(object|thing|item|one)] (called|named|then)
      - what (do|would|should) (you|we|i|people) call (this|it|that) [(object|thing|one)]
      - what (is|was) the name of (this|that|it) [(object|thing|one)]
      - what (is|was) (its|the) (name|category)
      - what (kind|sort|type) of (object|thing|item) is (this|it|that)
      - what (object|thing|item) is (this|it|that)
      - (do|can|could|would) you (know|tell me|say) what (this|it|that) [(object|thing|one|item)] is
      - (do|can|could) you (know|recognise|recognize|name|identify) (this|it|that) [(one|object|thing|item)]
      - what (do|would) you (think|say|guess) (this|it|that) [(object|thing|one)] is
      - what do you (think|say|guess) it is
      - (can|could|would) you (tell me|say) (its|the) (name|category)
      - (tell me|guess) what (this|it|that) is
      - what (is|was) it then
      - (and|so) what is it
      - (and|so|then|now|okay) (what|how) about (this|that|it) [(one|object|thing|item)]
      - (what|how) about (this|that) [(one|object|thing|item)]
      - (tell me|say) what you see
      - what do you see [(here|now)]
      - what (do|have) (we|you|i) (have|got) [(here|there)]
      - what (is|have we got) here
      - (any idea|guess) what (this|it|that) is
      - how do you call (this|it|that)
      - what am i (holding|showing you)
      - what (is|was) this object called
      - (name|identify) (this|it|that) [(object|thing)]
      - what is this called again
      - what could (it|this) be
      - what (do|did) i show you
  - acts: ask()
    family: object_questions
    patterns:
      - what (can|could) you see [(here|now|there)]
      - what would you call (it|this|that) [(one|object|thing|item)]
  - acts: ask()
    start: true
    family: object_questions
    patterns:
      - (know|recognise|recognize) (this|that|it) [(one|object|thing|item)]
  - acts: ask()
    whole: true
    family: object_questions
    patterns:
      - "[(and|so|okay|then)] [now] (this|that) [(one|object|thing|item)] [now]"
      - (this|that) (one|object|thing|item) (is|is called|called)
      - this is called
      - "[(and|so|okay)] (what|how) about (this|that|these|those) [(one|object|thing|item)] [now]"
  - acts: ask(attr={attr})
    patterns:
      - what {attr} (is|are|was) (it|this|that|they) [{any}]
      - what {attr} (is|are) (the|this|that|my|your) {any}
      - what (is|was) (the|its) {attr} [(of|of the) (it|this|that|object|thing)]
      - what (is|was) the {attr} of (this|that|the|my) {any}
      - (and|so|then|okay|what about|how about) (its|the) {attr}
      - (do|can|could|would) you (know|tell me|say) (its|the|what) {attr} [(it is|this is)]
      - (tell me|guess) (its|the|what) {attr} [(it is|this is)]
      - which {attr} (is|does) (it|this|that) [have]
      - what {attr} does (it|this|that) have
      - what {attr} do you (think|see|say) [(it is|this is)]
      - how about [(its|the)] {attr}
  - acts: ask(attr={attr})
    family: attribute_questions
    patterns:
      - (what|which) {attr} would you (say|call) (it|this|that) [(one|object|thing|item)] [(is|has)]
      - (any idea|do you know|can you tell me|could you tell me|tell me|guess) (what|which) {attr} (it|this|that) [(one|object|thing|item)] (is|has)
      - (do|can|could|would) you (know|tell me|say|name|guess|see) (its|the|what) {attr} of (it|this|that) [(one|object|thing|item)]
      - (do|can|could|would) you (name|guess|see) (its|the|what) {attr}
      - (name|guess|tell me) (its|the) {attr}
      - how would you describe (its|the) {attr}
      - (what|which) (kind|sort|type) of {attr} (is|does) (it|this|that) [have]
      - what {attr} (is|does) (it|this|that) (one|object|thing|item) [have]
      - (now|and|so|okay) (tell me|what is) (its|the) {attr}
      - (and|so|okay|then) what {attr} [(is it|is this|now)]
      - (its|the) {attr} is what
      - what is the {attr} of (it|this|that) [(one|object|thing|item)]
  - acts: ask(attr={attr})
    whole: true
    patterns:
      - what {attr}
      - (its|the) {attr}
      - and [(its|the)] {attr}
  - acts: ask(attr={attr})
    whole: true
    family: attribute_questions
    patterns:
      - "{attr}"
      - (its|the) {attr} [of (it|this|that) [(one|object|thing|item)]] [is]
  # An either-or question asks for the attribute: "is it a lime or a lemon?" is ask().
  - acts: ask(attr={value})
    family: questions_not_teaching
    patterns:
      - (is|was|are) (this|that|it|these|those) [(one|object|thing)] {value} or {any}
      - which (is it|one is it|is this|one) [,] {value} or {any}
      - (is|was) (its|the) {attr} {value} or {any}

  # ------------------------------------------------------------------ guesses: polar
  - acts: polar({value})
    patterns:
      - (is|was) (this|that|it) [(one|object|thing)] [(really|actually|maybe|perhaps)] {value}
      - (is|was) (this|that|it) [(one|object|thing)] {value} or not
      - (is|was) (this|that|it) [(one|object|thing)] {value} (right|correct|am i right)
      - (are|were) (these|those|they) {value}
      - (this|that|it) is {value} (right|correct|yes|no|is it not|am i right|is that right|is that correct|yeah)
      - (this|that|it) (is|must be|could be|might be|should be|looks like) {value} (right|correct|am i right|is that right|is that correct|is it|yes|yeah|no)
      - "{value} (right|correct|am i right|is that right|is that correct|is it)"
      - (could|might|can|would) (this|it|that) be {value}
      - (i think|i guess|i believe|my guess is) [(it|this|that)] [is] {value} (right|am i right|is that right|is that correct|correct)
      - (is it|is this) (a|an) {value}
      - do you (mean|think it is|think this is) {value}
      - (should|do) i call (it|this) {value}
      - (am i right|is it right) (that|to say) (it|this) is {value}
      - does (it|this|that) look like {value}
      - (would|could|should) you say (it|this|that) is {value}
      - is (its|the) {attr} {value}
      - (is it|is this) {value} in (colour|color)
  - acts: polar({value})
    family: questions_not_teaching
    patterns:
      - (can|do|could) you see (a|an|the|my|any) {value}
      - do you think (it is|this is|that is) {value}

  # ------------------------------------------------------------------ dont_know
  - acts: dont_know()
    patterns:
      - i (do not|really do not|honestly do not|just do not|did not) know [(what (it|this|that) is|what it is called|its name|the name|the answer|this one|that one|this|that)]
      - i have (no|not a) (idea|clue) [(what (it|this|that) is|what it is called)]
      - (do not|did not) know [(what (it|this|that) is|either|sorry)]
      - (no|not a) (idea|clue) [(what (it|this|that) is|what it is called)]
      - i am not (sure|certain) [(what (it|this|that) is|about this|about that)]
      - not (sure|certain)
      - i (can not|could not) (tell|say|guess|remember|recognise|recognize) [(what (it|this|that) is|it|this|that)]
      - i (do not|can not) (recognise|recognize) (it|this|that)
      - (who|heaven) knows
      - i (have|got) no (idea|clue)
      - i (have never|never) seen (this|it|that|one) [before]
      - (beats|search) me
      - i do not (have|really have) (a|any) (clue|idea)
      - it is (new|unknown) to me
      - i am (clueless|lost|stumped|unsure)
  - acts: dont_know(attr={attr})
    patterns:
      - i (do not|did not) know (the|its|what|which) {attr} [(it is|this is)]
      - i am not sure (about|of) (the|its|what) {attr}
      - i (can not|could not) (tell|say|guess) (the|its|what) {attr}
      - i have no idea (about|of) (the|its|what) {attr}
      - no idea (about|of) (the|its|what) {attr}

  # ------------------------------------------------------------------ repeat
  - acts: repeat()
    patterns:
      - (say|repeat) (that|it|this) [again]
      - (can|could|would) you (say that again|say it again|repeat that|repeat it|repeat|repeat yourself|say again)
      - (pardon|come again|excuse me|what was that|what did you say|what did you just say|say again|once more|one more time|repeat please)
      - i did not (catch|get|hear|understand) (that|it|you|what you said)
      - i (could not|can not) (hear|understand) (you|that|it)
      - (what|sorry) (did you|was that)
      - again please
  # Inviting another go: "once more?"; with the attribute named, "try the shape again".
  - acts: repeat()
    family: repeat_requests
    patterns:
      - (try|guess|go) (again|once more|one more time)
      - (have|give it|take|make) (another|a second) (try|go|guess|shot)
      - another (try|go|guess|shot)
      - (do|would) you (want|like) to (try|guess|have another go|have another try|go) [(again|once more|one more time)]
      - (want|like) to (try|guess) (again|once more|one more time)
      - (could|can|would) you (try|guess) again
  - acts: repeat(attr={attr})
    family: repeat_requests
    patterns:
      - (try|guess|have another go at|have a go at|give) (the|its) {attr} (again|once more|one more time|another try|another go|another guess)
      - (have another go|have a go|another go|another try|another guess) at (the|its) {attr}
      - (do|would) you (want|like) to (try|guess|have another go at|have another try at|have a go at) (the|its) {attr} [(again|once more|one more time)]
      - (want|like) to (try|guess) (the|its) {attr} (again|once more|one more time)
  - acts: repeat()
    whole: true
    family: repeat_requests
    patterns:
      - (once again|again|once more|one more time|repeat|what|huh|come again|say what|repeat that)

  # ------------------------------------------------------------------ greet / bye
  - acts: greet()
    patterns:
      - (hello|hi|hey|hiya|howdy|greetings|yo)
      - (hello|hi|hey) there
      - good (morning|afternoon|evening|day)
      - nice to (meet|see) you
      - how are you [doing]
  - acts: bye()
    patterns:
      - (bye|goodbye|bye bye|farewell|ciao|cheerio)
      - (see you|see ya|talk to you) [(later|soon|tomorrow|next time|around)]
      - good (night|bye)
      - (that is|this is) (all|it) for (now|today)
      - (we are|i am) (done|finished)
      - (that is|this is) all [(for now|for today)] [(thanks|thank you)]
      - "[(that is|this is)] enough [(for now|for today)]"
      - (thanks|thank you|okay|okay then|all right) (bye|goodbye|bye bye|that is all)
      - (that is|this is) (all|it) for (now|today) [(bye|goodbye)]
      - have a (nice|good) (day|one|evening)
