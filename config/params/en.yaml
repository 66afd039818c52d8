# English parameter set for the Cosi et al. (2003) coarticulation model: Festival's English
# "radio" phone set (voice kal_diphone), including the silence `pau`.
#
# Fitted on real English articulography (written by docs/fit/make_params_en.py; how it is judged:
# docs/performance.md, "Lips against real speakers"): the Haskins IEEE rate-comparison speaker F01
# ("The birch canoe slid on the smooth planks."), MOCHA-TIMIT fsew0_001 ("This was easy for us.")
# and the X-ray microbeam jw11 /sa/ series, planned from their reference phone timings. Start:
# docs/fit/en-mapped.yaml, whose targets are the Italian measurements of config/params/it.yaml
# mapped to the nearest English phone (the set this one replaces). The fit:
#   animatronic fit CORPUS --params docs/fit/en-mapped.yaml --channels ULO,LLO,JO --free target
#     --normalise --prior 0.003 --lead 0.01 --keep-closures --speech-only
#     --bound target=0: --max-evaluations 300
# i.e. least squares of every phone's target on ULO LLO JO, with an offset and a gain per
# speaker and channel (speakers differ in size; each recording measures from its own zero),
# every target pulled towards its start by the prior, none below contact (lips) or rest (jaw),
# since only a closure presses the lips together. The prior's weight was chosen by the
# leave-one-recording-out score, as was the lead. Speakers' normalisation (offset mm, gain):
#   F01: ULO +2.18 x1.61, LLO +3.17 x1.19, JO -6.24 x0.54
#   fsew0: ULO +0.96 x1.56, LLO -0.48 x2.21, JO -9.68 x1.33
#   jw11: ULO -3.33 x3.29, LLO -0.13 x1.79, JO -60.69 x14.52
# Fitted: the targets of the phones the recordings speak (each line names the recordings and
# their frames inside the phone). Not fitted, kept from the mapped set: LW (no recording measures
# the mouth corners), ULP and LLP (the real protrusion spans many times the mapped one: a scale
# the speakers' gains cannot tell from the targets), every dominance coefficient (theta, c:
# freeing them scored lower held out), and every phone the recordings do not have (on its line).
# Closures (/p b m f v/): dominance, resistance 1 and lip targets kept (Table 2 for /p b m/: what
# closes the lips at any rate, and how far they press, which sensors cannot see; they pin the
# lips' zero for the other phones); only their jaw is fitted. /hh hv/ keep alpha 0.3.
model: cosi
shape: look-ahead
silence: pau
silence_max: 0.3
# The movement runs 10 ms ahead of the phone timings (docs/model.md, "Lead"): real lips
# lead the acoustic boundaries; the fitted targets and dominance carry most of it, and this lead
# raised the mean held-out r of lips and jaw by 0.01 (docs/performance.md; 40 ms lowered both).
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
  aa: {ULO: 0.96, LLO: 9.64, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 5.45}   # fitted (Haskins F01 12, XRMB jw11 280 frames)
  ah: {ULO: 3.70, LLO: 5.22, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 6.85}   # fitted (MOCHA fsew0 7 frames)
  aw: {ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (a (onset))
  ay: {ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (a (onset))
  ae: {ULO: 2.94, LLO: 24.28, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 32.17}   # fitted (Haskins F01 6 frames)
  eh: {ULO: 5.92, LLO: 10.52, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 19.85}   # not in the recordings: the mapped value (E)
  ey: {ULO: 3.66, LLO: 6.51, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 13.15}   # not in the recordings: the mapped value (e)
  ax: {ULO: 0.40, LLO: 1.83, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 8.33}   # fitted (Haskins F01 9, MOCHA fsew0 11 frames)
  axr: {ULO: 3.66, LLO: 6.51, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 13.15}   # not in the recordings: the mapped value (e)
  er: {ULO: 1.64, LLO: 9.79, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 17.03}   # fitted (Haskins F01 12 frames)
  ih: {ULO: 1.58, LLO: 5.58, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 7.42}   # fitted (Haskins F01 10, MOCHA fsew0 8 frames)
  iy: {ULO: 1.73, LLO: 3.91, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 9.36}   # fitted (MOCHA fsew0 30 frames)
  y: {ULO: 3.45, LLO: 6.13, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 12.26}   # not in the recordings: the mapped value (i (palatal glide))
  ao: {ULO: 5.66, LLO: 10.06, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 18.76}   # not in the recordings: the mapped value (O)
  oy: {ULO: 5.66, LLO: 10.06, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 18.76}   # not in the recordings: the mapped value (O (onset))
  ow: {ULO: 3.43, LLO: 6.09, ULP: 0.65, LLP: 0.43, LW: -0.73, JO: 11.86}   # not in the recordings: the mapped value (o)
  uh: {ULO: 2.98, LLO: 5.30, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 9.67}   # not in the recordings: the mapped value (u)
  uw: {ULO: 1.34, LLO: 2.38, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 5.18}   # fitted (Haskins F01 28 frames)
  w: {ULO: 0.00, LLO: 0.00, ULP: 0.70, LLP: 0.64, LW: -3.31, JO: 7.11}   # fitted (MOCHA fsew0 3 frames)
  hh: {alpha: 0.3, ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it)
  hv: {alpha: 0.3, ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it)
  p: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.49, LLO: -2.65, ULP: -0.05, LLP: -0.03, LW: 0.23, JO: 9.64}   # fitted (Haskins F01 9 frames)
  b: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.584, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.35, LLO: -2.40, ULP: -0.05, LLP: -0.02, LW: 1.61, JO: 6.39}   # fitted (Haskins F01 10 frames)
  m: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: 6.53}   # fitted (Haskins F01 10 frames)
  em: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: 3.50}   # not in the recordings: the mapped value (syllabic m)
  f: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: 8.66}   # fitted (MOCHA fsew0 7 frames)
  v: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: 6.44}   # not in the recordings: the mapped value (labiodentals: the /p/ row's dominance, resistance 1)
  t: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (dentals / alveolars (Italian t row))
  d: {ULO: 1.02, LLO: 1.66, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 11.60}   # fitted (Haskins F01 4 frames)
  dx: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (flap)
  s: {ULO: 1.11, LLO: 0.00, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 4.08}   # fitted (Haskins F01 40, MOCHA fsew0 36, XRMB jw11 145 frames)
  z: {ULO: 1.66, LLO: 1.65, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 4.68}   # fitted (MOCHA fsew0 13 frames)
  th: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (dental fricative)
  dh: {ULO: 1.39, LLO: 0.01, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.69}   # fitted (Haskins F01 10, MOCHA fsew0 7 frames)
  k: {ULO: 6.70, LLO: 4.94, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 0.00}   # fitted (Haskins F01 18 frames)
  g: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 13.56}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row))
  n: {ULO: 0.93, LLO: 6.78, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 22.71}   # fitted (Haskins F01 12 frames)
  en: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 13.56}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row))
  nx: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 13.56}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row))
  ng: {ULO: 1.98, LLO: 0.95, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 8.25}   # fitted (Haskins F01 3 frames)
  l: {ULO: 0.71, LLO: 10.79, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 10.84}   # fitted (Haskins F01 14 frames)
  el: {ULO: 5.82, LLO: 10.35, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 18.08}   # not in the recordings: the mapped value (laterals (Italian l row))
  ch: {ULO: 7.83, LLO: 0.00, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 0.00}   # fitted (Haskins F01 13 frames)
  jh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  sh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  zh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  r: {ULO: 1.06, LLO: 0.07, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 9.75}   # fitted (MOCHA fsew0 10 frames)
