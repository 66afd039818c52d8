# English parameter set for the Cosi et al. (2003) coarticulation model: Festival's English
# "radio" phone set (voice kal_diphone), including the silence `pau`.
#
# There are no English lip measurements to hand: targets reuse the Italian measurements of
# config/params/it.yaml (mm from rest), each English phone taking the Italian phone of
# the nearest articulation (documented per line). Consonants come from the /a/ context, the
# least coloured. This is a documented judgement, meant as the starting point for
# `animatronic fit` on English recordings (e.g. the MOCHA-TIMIT sample).
#
# Dominance: /p b m em/ take the paper's Table 2 on every channel; /f v/ the /p/ row (no
# labiodental row in the paper). Resistance 1 for /p b m f v/ (and em, a syllabic m).
# /hh hv/ take the open vowel's shape but a low dominance (alpha 0.3): h has no lip gesture of
# its own and takes its neighbours' shape. Everything else keeps the model's defaults
# (docs/model.md).
model: cosi
shape: look-ahead
silence: pau
silence_max: 0.3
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
  pau: {ULO: 0.0, LLO: 0.0, ULP: 0.0, LLP: 0.0, LW: 0.0, JO: 0.0}

  # ---- vowels and diphthongs (Italian vowel of the nearest quality; diphthongs: their onset)
  aa: &a {ULO: 3.88, LLO: 6.89, JO: 14.05, LW: 0.90, ULP: -0.10, LLP: -0.11}   # a
  ah: *a                                                                      # a
  aw: *a                                                                      # a (onset)
  ay: *a                                                                      # a (onset)
  ae: &E {ULO: 5.92, LLO: 10.52, JO: 19.85, LW: 1.33, ULP: -0.42, LLP: -0.22}   # E (open front)
  eh: *E                                                                      # E
  ey: &e {ULO: 3.66, LLO: 6.51, JO: 13.15, LW: 1.24, ULP: -0.35, LLP: -0.10}    # e
  ax: *e                                                                      # e (mid, unrounded)
  axr: *e                                                                     # e
  er: *e                                                                      # e
  ih: &i {ULO: 3.45, LLO: 6.13, JO: 12.26, LW: 1.57, ULP: -0.60, LLP: -0.10}    # i
  iy: *i                                                                      # i
  y: *i                                                                       # i (palatal glide)
  ao: &O {ULO: 5.66, LLO: 10.06, JO: 18.76, LW: -0.90, ULP: 0.75, LLP: 0.46}    # O
  oy: *O                                                                      # O (onset)
  ow: {ULO: 3.43, LLO: 6.09, JO: 11.86, LW: -0.73, ULP: 0.65, LLP: 0.43}       # o
  uh: &u {ULO: 2.98, LLO: 5.30, JO: 9.67, LW: -2.36, ULP: 1.40, LLP: 0.96}      # u
  uw: *u                                                                      # u
  w: {ULO: 2.36, LLO: 4.20, JO: 7.22, LW: -3.31, ULP: 0.70, LLP: 0.64}         # w

  # ---- glottal: the open vowel's shape with low dominance, so the neighbours shape it
  hh: &h {alpha: 0.3, ULO: 3.88, LLO: 6.89, JO: 14.05, LW: 0.90, ULP: -0.10, LLP: -0.11}
  hv: *h

  # ---- bilabials: Table 2 dominance, resistance 1
  p:
    {resistance: 1.0, theta_bw: 8.907, theta_fw: 3.0, c_bw: 0.881, c_fw: 2.072, beta_bw: 0.025, beta_fw: 0.025,
     ULO: -1.49, LLO: -2.65, JO: 3.53, LW: 0.23, ULP: -0.05, LLP: -0.03}
  b:
    {resistance: 1.0, theta_bw: 8.907, theta_fw: 3.0, c_bw: 0.584, c_fw: 2.072, beta_bw: 0.025, beta_fw: 0.025,
     ULO: -1.35, LLO: -2.40, JO: 3.28, LW: 1.61, ULP: -0.05, LLP: -0.02}
  m: &m
    {resistance: 1.0, theta_bw: 8.907, theta_fw: 3.0, c_bw: 0.386, c_fw: 0.595, beta_bw: 0.025, beta_fw: 0.025,
     ULO: -1.23, LLO: -2.19, JO: 3.50, LW: 0.19, ULP: -0.05, LLP: -0.03}
  em: *m                                                                      # syllabic m

  # ---- labiodentals: the /p/ row's dominance, resistance 1
  f: &f
    {resistance: 1.0, theta_bw: 8.907, theta_fw: 3.0, c_bw: 0.881, c_fw: 2.072, beta_bw: 0.025, beta_fw: 0.025,
     ULO: 0.20, LLO: 0.35, JO: 6.44, LW: 1.70, ULP: -0.05, LLP: -2.30}
  v: *f

  # ---- dentals / alveolars (Italian t row)
  t: &t {ULO: 3.06, LLO: 5.45, JO: 10.63, LW: 1.36, ULP: -0.15, LLP: -0.05}
  d: *t
  dx: *t                                                                      # flap
  s: *t
  z: *t
  th: *t                                                                      # dental fricative
  dh: *t

  # ---- velars, nasals (Italian "k, also g, n, r" row)
  k: &k {ULO: 3.82, LLO: 6.79, JO: 13.56, LW: 1.32, ULP: -0.41, LLP: -0.24}
  g: *k
  n: *k
  en: *k
  nx: *k
  ng: *k

  # ---- laterals (Italian l row)
  l: &l {ULO: 5.82, LLO: 10.35, JO: 18.08, LW: 1.50, ULP: -0.41, LLP: -0.24}
  el: *l

  # ---- postalveolars and English r, which is lip-rounded (Italian "tS, also S" row)
  ch: &tS {ULO: 2.42, LLO: 4.30, JO: 7.92, LW: -2.07, ULP: 1.48, LLP: 0.95}
  jh: *tS
  sh: *tS
  zh: *tS
  r: *tS
