# ARPAbet with stress digits (the CMU Pronouncing Dictionary's 39 phonemes; vowels carry 0 =
# unstressed, 1 = primary, 2 = secondary stress), as CMUdict, the Montreal Forced Aligner's English
# ARPAbet model, the Penn Phonetics Lab Forced Aligner and the Haskins IEEE rate-comparison
# database write them -> Festival English radio labels (config/params/en.yaml).
#
# Stress changes the lips little, except in the two vowels whose unstressed form is a different
# vowel: AH0 is the schwa (ax), AH1/AH2 the STRUT vowel (ah); ER0 the unstressed r-coloured schwa
# (axr), ER1/ER2 the NURSE vowel (er). A vowel written without a digit (the 39-phoneme set without
# stress) maps as if stressed. Pauses: sp (short pause) and sil (silence), as the aligners write
# them; spn (MFA's "spoken noise", an unknown word) is also mapped to pau, since its lips are unknown.
name: arpabet
target: en
map:
  sp: pau
  sil: pau
  SIL: pau
  spn: pau
  AA: aa
  AA0: aa
  AA1: aa
  AA2: aa
  AE: ae
  AE0: ae
  AE1: ae
  AE2: ae
  AO: ao
  AO0: ao
  AO1: ao
  AO2: ao
  AW: aw
  AW0: aw
  AW1: aw
  AW2: aw
  AY: ay
  AY0: ay
  AY1: ay
  AY2: ay
  EH: eh
  EH0: eh
  EH1: eh
  EH2: eh
  EY: ey
  EY0: ey
  EY1: ey
  EY2: ey
  IH: ih
  IH0: ih
  IH1: ih
  IH2: ih
  IY: iy
  IY0: iy
  IY1: iy
  IY2: iy
  OW: ow
  OW0: ow
  OW1: ow
  OW2: ow
  OY: oy
  OY0: oy
  OY1: oy
  OY2: oy
  UH: uh
  UH0: uh
  UH1: uh
  UH2: uh
  UW: uw
  UW0: uw
  UW1: uw
  UW2: uw
  AH: ah
  AH0: ax
  AH1: ah
  AH2: ah
  ER: er
  ER0: axr
  ER1: er
  ER2: er
  B: b
  CH: ch
  D: d
  DH: dh
  F: f
  G: g
  HH: hh
  JH: jh
  K: k
  L: l
  M: m
  N: n
  NG: ng
  P: p
  R: r
  S: s
  SH: sh
  T: t
  TH: th
  V: v
  W: w
  Y: y
  Z: z
  ZH: zh
