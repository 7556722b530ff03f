# Pronunciations the offline recogniser (dialogue/asr.py) adds to its acoustic model's dictionary
# (pocketsphinx's cmudict-en-us): words of vocabulary.yml, language.yml and intents.yml that the
# dictionary lacks, so the recogniser can hear them. `python -m dialogue transcribe` and
# dialogue.asr.build_jsgf().unpronounceable list what is still missing.
# Phones: the en-us model's ARPAbet set (AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K
# L M N NG OW OY P R S SH T TH UH UW V W Y Z ZH), one pronunciation per word, American English.
version: 1
words:
  ball-shaped: B AO L SH EY P T
  capsicum: K AE P S IH K AH M
  champignon: SH AE M P IH N Y AH N
  cornflakes: K AO R N F L EY K S
  egg-shaped: EH G SH EY P T
  gluestick: G L UW S T IH K
  greyish: G R EY IH SH
  highlighter: HH AY L AY T ER
  hiya: HH AY Y AH
  jotter: JH AA T ER
  nectarine: N EH K T ER IY N
  orangey: AO R AH N JH IY
  orangish: AO R AH N JH IH SH
  ramen: R AA M AH N
  roundish: R AW N D IH SH
  thats: DH AE T S
  woohoo: W UW HH UW
  yoghurt: Y OW G ER T
