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
#     --normalise --prior 0.01 --lead 0.01 --keep-closures --speech-only
#     --bound target=0: --max-evaluations 300
#   with the guards of animatronic/fit/english.py (SENTENCE_FIT; not command-line options):
#   jaw targets by class (mm): open 14-24, mid 9-14, close 0-12.3, consonant 0-12.3;
#   lips from contact to the mapped set's largest (1.5 times that for open and mid vowels, at
#   least 1.5/3 mm); each speaker's gain 0.5-2 and offset within 2 mm of its tightest
#   posture (adult speakers' lip and jaw movements differ in size by well under a factor of two;
#   the model's contact and rest are the tightest posture of every speaker);
#   a phone needs 5 frames inside its segments to move, and one seen in n frames has
#   sqrt(1 + 30/n) times the prior. The prior's weight and the lead were chosen by the
#   leave-one-recording-out score among the plausible sets. Speakers' normalisation (offset mm, gain):
#   F01: ULO +1.28 x1.41, LLO +1.58 x1.33, JO -7.33 x0.72
#   fsew0: ULO +1.68 x0.50, LLO -0.71 x1.25, JO -3.18 x0.50
# Fitted: the targets of the phones the recordings speak often enough (each line names the
# recordings and their frames inside the phone). Not fitted, kept from the mapped set (clipped into
# the class's box where it lies outside, said on the line): LW (no recording measures the mouth
# corners), ULP and LLP (the real protrusion spans many times the mapped one: a scale the
# speakers' gains cannot tell from the targets), every dominance coefficient (theta, c: freeing
# them scored lower held out), and every phone the recordings do not have or have too little of.
# Closures (/p b m f v/): dominance, resistance 1 and lip targets kept (Table 2 for /p b m/: what
# closes the lips at any rate, and how far they press, which sensors cannot see; they pin the
# lips' zero for the other phones); only their jaw is fitted. /hh hv/ keep alpha 0.3.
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
  aa: {ULO: 1.50, LLO: 7.70, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 16.72}   # fitted (Haskins F01 12 frames)
  ah: {ULO: 4.14, LLO: 7.80, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 12.92}   # fitted (MOCHA fsew0 7 frames)
  aw: {ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (a (onset))
  ay: {ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (a (onset))
  ae: {ULO: 5.42, LLO: 15.79, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 21.17}   # fitted (Haskins F01 6 frames)
  eh: {ULO: 5.92, LLO: 10.52, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 14.00}   # not in the recordings: the mapped value (E), JO clipped into the mid box
  ey: {ULO: 3.66, LLO: 6.51, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 13.15}   # not in the recordings: the mapped value (e)
  ax: {ULO: 2.01, LLO: 3.00, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 9.10}   # fitted (Haskins F01 9, MOCHA fsew0 11 frames)
  axr: {ULO: 3.66, LLO: 6.51, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 13.15}   # not in the recordings: the mapped value (e)
  er: {ULO: 4.03, LLO: 10.87, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 14.00}   # fitted (Haskins F01 12 frames)
  ih: {ULO: 1.90, LLO: 6.05, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 5.62}   # fitted (Haskins F01 10, MOCHA fsew0 8 frames)
  iy: {ULO: 3.52, LLO: 7.17, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 9.95}   # fitted (MOCHA fsew0 30 frames)
  y: {ULO: 3.45, LLO: 6.13, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 12.26}   # not in the recordings: the mapped value (i (palatal glide))
  ao: {ULO: 5.66, LLO: 10.06, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 18.76}   # not in the recordings: the mapped value (O)
  oy: {ULO: 5.66, LLO: 10.06, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 18.76}   # not in the recordings: the mapped value (O (onset))
  ow: {ULO: 3.43, LLO: 6.09, ULP: 0.65, LLP: 0.43, LW: -0.73, JO: 11.86}   # not in the recordings: the mapped value (o)
  uh: {ULO: 2.98, LLO: 5.30, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 9.67}   # not in the recordings: the mapped value (u)
  uw: {ULO: 2.41, LLO: 4.14, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 7.53}   # fitted (Haskins F01 28 frames)
  w: {ULO: 2.36, LLO: 4.20, ULP: 0.70, LLP: 0.64, LW: -3.31, JO: 7.22}   # too little evidence (3 frames < 5): the mapped value (w)
  hh: {alpha: 0.3, ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 12.30}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it), JO clipped into the consonant box
  hv: {alpha: 0.3, ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 12.30}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it), JO clipped into the consonant box
  p: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.49, LLO: -2.65, ULP: -0.05, LLP: -0.03, LW: 0.23, JO: 8.40}   # fitted (Haskins F01 9 frames)
  b: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.584, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.35, LLO: -2.40, ULP: -0.05, LLP: -0.02, LW: 1.61, JO: 6.29}   # fitted (Haskins F01 10 frames)
  m: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: 5.90}   # fitted (Haskins F01 10 frames)
  em: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: 3.50}   # not in the recordings: the mapped value (syllabic m)
  f: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: 8.86}   # fitted (MOCHA fsew0 7 frames)
  v: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: 6.44}   # not in the recordings: the mapped value (labiodentals: the /p/ row's dominance, resistance 1)
  t: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (dentals / alveolars (Italian t row))
  d: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # too little evidence (4 frames < 5): the mapped value (dentals / alveolars (Italian t row))
  dx: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (flap)
  s: {ULO: 1.81, LLO: 1.09, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 0.00}   # fitted (Haskins F01 40, MOCHA fsew0 36 frames)
  z: {ULO: 2.91, LLO: 2.75, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 3.80}   # fitted (MOCHA fsew0 13 frames)
  th: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (dental fricative)
  dh: {ULO: 2.06, LLO: 2.01, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.38}   # fitted (Haskins F01 10, MOCHA fsew0 7 frames)
  k: {ULO: 5.92, LLO: 7.34, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 3.59}   # fitted (Haskins F01 18 frames)
  g: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 12.30}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row)), JO clipped into the consonant box
  n: {ULO: 2.48, LLO: 7.10, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 12.30}   # fitted (Haskins F01 12 frames)
  en: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 12.30}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row)), JO clipped into the consonant box
  nx: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 12.30}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row)), JO clipped into the consonant box
  ng: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 12.30}   # too little evidence (3 frames < 5): the mapped value (velars, nasals (Italian "k, also g, n, r" row)), JO clipped into the consonant box
  l: {ULO: 2.38, LLO: 10.52, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 11.62}   # fitted (Haskins F01 14 frames)
  el: {ULO: 5.82, LLO: 10.35, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 12.30}   # not in the recordings: the mapped value (laterals (Italian l row)), JO clipped into the consonant box
  ch: {ULO: 5.92, LLO: 1.59, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 1.70}   # fitted (Haskins F01 13 frames)
  jh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  sh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  zh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  r: {ULO: 2.39, LLO: 2.90, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 8.79}   # fitted (MOCHA fsew0 10 frames)
