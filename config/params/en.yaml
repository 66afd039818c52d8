# English parameter set for the Cosi et al. (2003) coarticulation model: Festival's English
# "radio" phone set (voice kal_diphone), including the silence `pau`.
#
# Fitted on real English articulography (written by docs/fit/make_params_en.py; how it is judged:
# docs/performance.md, "Lips against real speakers"; the guards: docs/fit.md, "Plausible
# targets"): the Haskins IEEE rate-comparison speaker F01 ("The birch canoe slid on the smooth
# planks.") and MOCHA-TIMIT fsew0_001 ("This was easy for us."), planned from their reference
# phone timings. The X-ray microbeam jw11 /sa/ series informs no target (two phones, which its
# speaker's offset and gain alone would fit): it is only judged. Start: docs/fit/en-mapped.yaml
# (the Italian measurements of config/params/it.yaml mapped to the nearest English phone, the set
# this one replaces), each target clipped into its phone class's box. The fit:
#   animatronic fit CORPUS --params docs/fit/en-mapped.yaml --channels ULO,LLO,JO --free target
#     --normalise --prior 0.001 --lead 0.01 --keep-closures --speech-only
#     --bound target=0: --max-evaluations 300
#   with the guards of animatronic/fit/english.py (SENTENCE_FIT; not command-line options):
#   jaw targets by class (mm): open 14-24, mid 9-14, close 0-12.3, consonant 0-12.3;
#   lips from contact to the mapped set's largest (1.5 times that for open and mid vowels, at
#   least 1.5/3 mm); each speaker's gain 0.5-2 and offset within 2 mm of its tightest
#   posture (adult speakers' lip and jaw movements differ in size by well under a factor of two;
#   the model's contact and rest are the tightest posture of every speaker);
#   targets tied through phonological classes (docs/fit.md, "Classes"): the lips by place and
#   rounding (rounded, front, central vowels, coronal, dorsal consonants), the jaw by vowel height
#   (open, mid, close) and consonant class (coronal; labial, velar, /h/, /r/): each class's targets
#   share a shift under the prior, each phone deviates from it under the prior, and a phone with
#   fewer than 5 frames inside its segments moves with its class only; a phone seen in n
#   frames has sqrt(1 + 30/n) times the prior. On the jaw, p b m em f v k g ng hh hv r
#   have the ordinary dominance at alpha 0.1 (their jaw follows the vowels: Keating et al. 1994).
#   On the lips' heights every phone has resistance 1 (a phone's influence on the lip aperture
#   ends at its neighbours' targets); the protrusion and mouth corners keep 0.97.
#   The prior's weight, the lead, that alpha and that resistance were chosen by the
#   leave-one-recording-out score of these recordings. Speakers' normalisation (offset mm, gain):
#   F01: ULO +1.28 x1.17, LLO +1.58 x0.93, JO -7.33 x0.71
#   fsew0: ULO +0.89 x0.84, LLO -0.14 x0.68, JO -3.02 x0.63
# Fitted: the targets of the phones the recordings speak often enough (each line names the
# recordings and their frames inside the phone). Not fitted, kept from the mapped set (clipped into
# the class's box where it lies outside, said on the line): LW (no recording measures the mouth
# corners), ULP and LLP (the real protrusion spans many times the mapped one: a scale the
# speakers' gains cannot tell from the targets), every dominance coefficient (theta, c: freeing
# them, per phone or shared by all, scored lower held out), and every phone the recordings do not
# have or have too little of (moved with its class where the class moved, said on the line).
# Closures (/p b m f v/): lip dominance, resistance 1 and lip targets kept (Table 2 for /p b m/:
# what closes the lips at any rate, and how far they press, which sensors cannot see; they pin
# the lips' zero for the other phones); only their jaw is fitted. /hh hv/ keep alpha 0.3 on the lips.
# Resistance (docs/model.md): a phone's resistance bounds its neighbours' influence; 1 on ULO/LLO.
model: cosi
shape: look-ahead
silence: pau
silence_max: 0.3
# The movement runs 10 ms ahead of the phone timings (docs/model.md, "Lead"): real lips
# lead the acoustic boundaries; the fitted targets carry most of it, and this lead scored best
# held out of 0, 10 and 20 ms (docs/performance.md).
lead: 0.01
channels: [ULO, LLO, ULP, LLP, LW, JO]
defaults:
  alpha: 1.0
  theta_bw: 15.0
  theta_fw: 15.0
  c_bw: 1.0
  c_fw: 1.0
  resistance: 0.97
aliases:
  pau: ["h#", "brth", "#", "sil", "_", "sp", "SIL"]
# Closures: the phones the shaping stage closes on the robot (the lips meet: bilabial) or
# brings the lower lip to its target for (labiodental: lower lip at the upper teeth).
closures:
  bilabial: [p, b, m, em]
  labiodental: [f, v]
phonemes:
  pau: {ULO: 0.00, LLO: 0.00, ULP: 0.00, LLP: 0.00, LW: 0.00, JO: 0.00}   # rest: 0 mm (not fitted; pauses are the speaker's own posture)
  aa: {ULO: {target: 1.50, resistance: 1}, LLO: {target: 10.89, resistance: 1}, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 24.00}   # fitted (Haskins F01 12 frames)
  ah: {ULO: {target: 2.82, resistance: 1}, LLO: {target: 6.38, resistance: 1}, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 9.00}   # fitted (MOCHA fsew0 7 frames)
  aw: {ULO: {target: 2.26, resistance: 1}, LLO: {target: 7.08, resistance: 1}, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 15.60}   # not in the recordings: the mapped value (a (onset)), moved with its class on ULO/LLO/JO
  ay: {ULO: {target: 2.26, resistance: 1}, LLO: {target: 7.08, resistance: 1}, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 15.60}   # not in the recordings: the mapped value (a (onset)), moved with its class on ULO/LLO/JO
  ae: {ULO: {target: 2.20, resistance: 1}, LLO: {target: 14.04, resistance: 1}, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 16.75}   # fitted (Haskins F01 6 frames)
  eh: {ULO: {target: 3.75, resistance: 1}, LLO: {target: 13.53, resistance: 1}, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 11.11}   # not in the recordings: the mapped value (E), moved with its class on ULO/LLO/JO, JO clipped into the mid box
  ey: {ULO: {target: 1.50, resistance: 1}, LLO: {target: 9.52, resistance: 1}, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 10.26}   # not in the recordings: the mapped value (e), moved with its class on ULO/LLO/JO
  ax: {ULO: {target: 2.04, resistance: 1}, LLO: {target: 3.98, resistance: 1}, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 9.00}   # fitted (Haskins F01 9, MOCHA fsew0 11 frames)
  axr: {ULO: {target: 2.04, resistance: 1}, LLO: {target: 6.70, resistance: 1}, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 10.26}   # not in the recordings: the mapped value (e), moved with its class on ULO/LLO/JO
  er: {ULO: {target: 1.50, resistance: 1}, LLO: {target: 5.96, resistance: 1}, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 12.73}   # fitted (Haskins F01 12 frames)
  ih: {ULO: {target: 2.54, resistance: 1}, LLO: {target: 9.13, resistance: 1}, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 4.51}   # fitted (Haskins F01 10, MOCHA fsew0 8 frames)
  iy: {ULO: {target: 2.72, resistance: 1}, LLO: {target: 9.14, resistance: 1}, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 9.64}   # fitted (MOCHA fsew0 30 frames)
  y: {ULO: {target: 1.28, resistance: 1}, LLO: {target: 9.14, resistance: 1}, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 5.27}   # not in the recordings: the mapped value (i (palatal glide)), moved with its class on ULO/LLO/JO
  ao: {ULO: {target: 3.63, resistance: 1}, LLO: {target: 6.77, resistance: 1}, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 20.31}   # not in the recordings: the mapped value (O), moved with its class on ULO/LLO/JO
  oy: {ULO: {target: 3.63, resistance: 1}, LLO: {target: 6.77, resistance: 1}, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 20.31}   # not in the recordings: the mapped value (O (onset)), moved with its class on ULO/LLO/JO
  ow: {ULO: {target: 1.50, resistance: 1}, LLO: {target: 3.00, resistance: 1}, ULP: 0.65, LLP: 0.43, LW: -0.73, JO: 9.00}   # not in the recordings: the mapped value (o), moved with its class on ULO/LLO/JO
  uh: {ULO: {target: 0.95, resistance: 1}, LLO: {target: 2.01, resistance: 1}, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 2.68}   # not in the recordings: the mapped value (u), moved with its class on ULO/LLO/JO
  uw: {ULO: {target: 1.53, resistance: 1}, LLO: {target: 3.39, resistance: 1}, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 6.93}   # fitted (Haskins F01 28 frames)
  w: {ULO: {target: 0.00, resistance: 1}, LLO: {target: 0.64, resistance: 1}, ULP: 0.70, LLP: 0.64, LW: -3.31, JO: 0.00}   # too little evidence (3 frames < 5): the mapped value (w), moved with its class on ULO/LLO/JO
  hh: {alpha: 0.3, ULO: {target: 2.80, resistance: 1}, LLO: {target: 7.82, resistance: 1}, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: {target: 8.62, alpha: 0.1}}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  hv: {alpha: 0.3, ULO: {target: 2.80, resistance: 1}, LLO: {target: 7.82, resistance: 1}, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: {target: 8.62, alpha: 0.1}}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  p: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.49, LLO: -2.65, ULP: -0.05, LLP: -0.03, LW: 0.23, JO: {target: 2.97, alpha: 0.1, theta_bw: 15, theta_fw: 15, c_bw: 1, c_fw: 1, resistance: 0.97, beta_bw: 0, beta_fw: 0}}   # fitted (Haskins F01 9 frames)
  b: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.584, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.35, LLO: -2.40, ULP: -0.05, LLP: -0.02, LW: 1.61, JO: {target: 0.21, alpha: 0.1, theta_bw: 15, theta_fw: 15, c_bw: 1, c_fw: 1, resistance: 0.97, beta_bw: 0, beta_fw: 0}}   # fitted (Haskins F01 10 frames)
  m: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: {target: 0.00, alpha: 0.1, theta_bw: 15, theta_fw: 15, c_bw: 1, c_fw: 1, resistance: 0.97, beta_bw: 0, beta_fw: 0}}   # fitted (Haskins F01 10 frames)
  em: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: {target: 0.00, alpha: 0.1, theta_bw: 15, theta_fw: 15, c_bw: 1, c_fw: 1, resistance: 0.97, beta_bw: 0, beta_fw: 0}}   # not in the recordings: the mapped value (syllabic m), moved with its class on JO
  f: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: {target: 6.55, alpha: 0.1, theta_bw: 15, theta_fw: 15, c_bw: 1, c_fw: 1, resistance: 0.97, beta_bw: 0, beta_fw: 0}}   # fitted (MOCHA fsew0 7 frames)
  v: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: {target: 2.76, alpha: 0.1, theta_bw: 15, theta_fw: 15, c_bw: 1, c_fw: 1, resistance: 0.97, beta_bw: 0, beta_fw: 0}}   # not in the recordings: the mapped value (labiodentals: the /p/ row's dominance, resistance 1), moved with its class on JO
  t: {ULO: {target: 2.13, resistance: 1}, LLO: {target: 6.01, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 3.73}   # not in the recordings: the mapped value (dentals / alveolars (Italian t row)), moved with its class on ULO/LLO/JO
  d: {ULO: {target: 2.23, resistance: 1}, LLO: {target: 6.65, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 3.28}   # too little evidence (4 frames < 5): the mapped value (dentals / alveolars (Italian t row)), moved with its class on ULO/LLO/JO
  dx: {ULO: {target: 2.13, resistance: 1}, LLO: {target: 6.01, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 3.73}   # not in the recordings: the mapped value (flap), moved with its class on ULO/LLO/JO
  s: {ULO: {target: 2.04, resistance: 1}, LLO: {target: 2.49, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 2.13}   # fitted (Haskins F01 40, MOCHA fsew0 36 frames)
  z: {ULO: {target: 2.80, resistance: 1}, LLO: {target: 5.69, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 0.00}   # fitted (MOCHA fsew0 13 frames)
  th: {ULO: {target: 2.13, resistance: 1}, LLO: {target: 6.01, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 3.73}   # not in the recordings: the mapped value (dental fricative), moved with its class on ULO/LLO/JO
  dh: {ULO: {target: 2.11, resistance: 1}, LLO: {target: 2.30, resistance: 1}, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 9.47}   # fitted (Haskins F01 10, MOCHA fsew0 7 frames)
  k: {ULO: {target: 3.70, resistance: 1}, LLO: {target: 4.44, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: {target: 0.00, alpha: 0.1}}   # fitted (Haskins F01 18 frames)
  g: {ULO: {target: 2.74, resistance: 1}, LLO: {target: 7.72, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: {target: 8.62, alpha: 0.1}}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row)), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  n: {ULO: {target: 2.22, resistance: 1}, LLO: {target: 5.78, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 10.88}   # fitted (Haskins F01 12 frames)
  en: {ULO: {target: 2.89, resistance: 1}, LLO: {target: 7.35, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 5.40}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row)), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  nx: {ULO: {target: 2.89, resistance: 1}, LLO: {target: 7.35, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 5.40}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row)), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  ng: {ULO: {target: 2.70, resistance: 1}, LLO: {target: 7.81, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: {target: 8.27, alpha: 0.1}}   # too little evidence (3 frames < 5): the mapped value (velars, nasals (Italian "k, also g, n, r" row)), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  l: {ULO: {target: 1.51, resistance: 1}, LLO: {target: 10.52, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 11.93}   # fitted (Haskins F01 14 frames)
  el: {ULO: {target: 4.89, resistance: 1}, LLO: {target: 10.52, resistance: 1}, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 5.40}   # not in the recordings: the mapped value (laterals (Italian l row)), moved with its class on ULO/LLO/JO, JO clipped into the consonant box
  ch: {ULO: {target: 5.31, resistance: 1}, LLO: {target: 0.28, resistance: 1}, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 0.00}   # fitted (Haskins F01 13 frames)
  jh: {ULO: {target: 0.39, resistance: 1}, LLO: {target: 1.01, resistance: 1}, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 1.02}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row)), moved with its class on ULO/LLO/JO
  sh: {ULO: {target: 0.39, resistance: 1}, LLO: {target: 1.01, resistance: 1}, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 1.02}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row)), moved with its class on ULO/LLO/JO
  zh: {ULO: {target: 0.39, resistance: 1}, LLO: {target: 1.01, resistance: 1}, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 1.02}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row)), moved with its class on ULO/LLO/JO
  r: {ULO: {target: 1.28, resistance: 1}, LLO: {target: 2.01, resistance: 1}, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: {target: 4.17, alpha: 0.1}}   # fitted (MOCHA fsew0 10 frames)
