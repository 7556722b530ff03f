# How an utterance is cleaned before the intent patterns see it, and how the acts a
# sentence yields are combined. Format: grammars/README.md.
version: 1

# Written forms replaced, word by word, before matching (keys are single tokens).
contractions:
  "it's": it is
  "its's": it is
  "that's": that is
  "this's": this is
  "what's": what is
  "whats": what is
  "who's": who is
  "there's": there is
  "here's": here is
  "isn't": is not
  "aren't": are not
  "wasn't": was not
  "don't": do not
  "dont": do not
  "doesn't": does not
  "didn't": did not
  "can't": can not
  "cannot": can not
  "couldn't": could not
  "won't": will not
  "i'm": i am
  "im": i am
  "i've": i have
  "i'd": i would
  "you're": you are
  "youre": you are
  "you've": you have
  "we're": we are
  "they're": they are
  "let's": let us
  "it'll": it will
  "ain't": is not
  "nah": no
  "naw": no
  "ya": yes
  "yea": yes
  "ok": okay
  "k": okay
  "okey": okay
  "kay": okay
  "alright": okay
  "thx": thanks
  "pls": please
  "plz": please
  "u": you
  "r": are
  "wat": what
  "wot": what
  "dunno": do not know
  "idk": i do not know
  "tho": though

# Hesitations and discourse noise: dropped wherever they occur ("um it's uh a lemon").
fillers: [um, umm, uh, uhh, uhm, er, err, erm, ehm, hmm, hm, mm, mmm, ah, ahh, eh, oh, ooh,
          oops, look, so, hey robot, robot, buddy, mate, please, actually, basically, honestly,
          just, then, really, i mean, let me see, let me think, sorry, listen, okay so, ok so]

# Stripped from the front of a value phrase: "it's [a] lime", "[my] mobile phone".
determiners: [a, an, the, my, your, our, his, her, their, its, some, this, that, these, those,
              one, another, kind of, sort of, type of, a kind of, a sort of, a type of, called]

# Dropped anywhere inside a value phrase: "a red one" is the colour red, "an apple thing"
# an apple. Attribute names ("red in colour") are dropped too.
empty_words: [one, ones, thing, object, item, in, with, very, quite, pretty, bit, little,
              kinda, sorta, of course, here, there, shaped, coloured, colored, light, dark,
              bright, pale]

# Words that are never part of a value: a value phrase stops before them, so
# "it is white and round" captures "white", and "no it is not" captures nothing.
stop_words: [and, or, but, is, are, was, were, be, been, it, this, that, not, no, yes, yeah,
             yep, right, correct, wrong, what, which, who, how, why, where, when, i, you, we,
             they, he, she, me, am, do, does, did, could, would, will, should, please,
             okay, sure, think, know, guess, say, said, call, tell, maybe, perhaps, again,
             because, so, then, also, too, as, if, than, on, at, to, for, from, by, about,
             good, great, well, done, job, perfect, exactly, indeed, hello, hi, bye, goodbye,
             thanks, thank, idea, sure, called, named, got, see, is, let, us, fine, nice,
             excellent, brilliant, awesome, wonderful, fantastic, cool, lovely, problem, worries,
             mind, enough, yup, yay, known]

# Fuzzy matching of typos and ASR errors to vocabulary forms (optimal string alignment
# distance: one edit, or swapping two neighbouring letters, costs 1).
fuzzy:
  min_length: 5          # shorter words are never corrected ("cap", "pear" stay as said)
  max_edits: 1           # for words of min_length .. long_length-1 letters
  long_length: 8
  max_edits_long: 2      # for words of long_length letters or more ("stapeler" -> "stapler")
  # Spellings that sound alike, rewritten in the word and the forms for a second comparison
  # within the same edits: "flashlite" is 3 edits from "flashlight" but sounds the same.
  sounds_like: {ight: ite, ph: f, ck: k}
  # Ordinary words one edit away from a form: never corrected to it.
  never: [union, melon, demon, lemonade, caps, plates, plater, poster, roller, torch's, limes,
          pearl, tomb, tower, power, mango, pitch, platter, bawl, water, later, taper, paper,
          cable, table, label, sponsor, bottles, shapes, coloured, colored, greener, redder,
          banner, manner, dinner, cooler, colder, bolder, folded, holder, marked, market,
          marker's, camel, cable, crayon, sponges, combs, bowls, balls, apples, peaches, onions,
          towels, notebooks, mugs, phones, white's, whiter, wider, brow, grown, crown, blur,
          blues, glues, grey's, greedy, yellows, round's, rounds, sounds, bound, found, pound,
          mound, wound, hound, ground, square's, squares, spare, stare, share, flats, float,
          floats, along, lung, song, strong, wrong, longer, purple's, people]

# Acts that, in the learner's previous turn, make a bare unknown word a label:
# after "what is this?" the answer "kettle" is inform(obj=kettle).
labels_after: [ask, dont_know, polar, reject]

# What may become a new label of an open attribute ("this is a kettle"): every word must
# match `word` (letters only, at least two) and be no stop word, no determiner and none of
# `never` (words of a naming frame or a hedge, not nouns: "it's known as", "it is still").
new_labels:
  word: "[a-z]{2,}"
  never: [known, still, also, even, only, once, more, most, less, much, many, time, times, another,
          other, same, such, now, ever, never, always, almost, nearly, half, close, like, kind, sort,
          type, try, go, shot, guess, again, what, very, quite, yay, yup, ok, okey, okay, nope, yep,
          right, wrong, correct, incorrect, true, false, here, there, thing, things, stuff, something,
          anything, nothing, them, none, "null", undefined]

# The other speaker's acts whose values are a guess that feedback on an attribute refers to:
# after "is it a red square?", "the colour is right" is ack(color=red).
guess_acts: [polar]

# Acts of one turn that combine, in order (see README): a bare act absorbs the same act
# with values ("no. it's not a shampoo" is reject(obj=shampoo)); two acts of one kind with
# different attributes join ("it's white. and round" is one inform); and these pairs fuse,
# when the other speaker's previous turn had one of the `after` acts (no `after`: always):
combine:
  # "yes, it's an apple" after a guess, "okay, apple" after being told: ack(obj=apple).
  # Not after a question: "that's fine, it's a comb" after "I don't know" teaches.
  - {first: ack, then: inform, into: ack, after: [polar, inform]}
  # After the other speaker's acknowledgement only an echo fuses ("okay, a banana" - "yes, a
  # banana"); "good, and the colour is green" teaches something new: ack(); inform(color=green).
  - {first: ack, then: inform, into: ack, after: [ack], echo: true}
  # "no, try again": the rejection says it; the invitation to guess again adds nothing.
  - {first: reject, then: repeat, into: reject}
