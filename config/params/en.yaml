# English parameter set for the Cosi et al. (2003) coarticulation model: Festival's English
# "radio" phone set (voice kal_diphone), including the silence `pau`.
#
# Fitted on real English articulography (written by docs/fit/make_params_en.py; how it is judged:
# docs/performance.md, "Lips against real speakers"): the Haskins IEEE rate-comparison speaker F01
# ("The birch canoe slid on the smooth planks."), MOCHA-TIMIT fsew0_001 ("This was easy for us.")
# and the X-ray microbeam jw11 /sa/ series, planned from their reference phone timings. Start:
# docs/fit/en-mapped.yaml, whose targets are the Italian measurements of config/params/it.yaml
# mapped to the nearest English phone (the set this one replaces). The fit:
#   animatronic fit CORPUS --params docs/fit/en-mapped.yaml --free target --normalise
#     --prior 0.003 --lead 0.01 --keep-closures --speech-only --max-evaluations 300
# i.e. least squares of every phone's target on ULO LLO ULP LLP JO, with an offset and a gain per
# speaker and channel (speakers differ in size; each recording measures from its own zero),
# every target pulled towards its start by the prior, whose weight was chosen by the
# leave-one-recording-out score, as was the lead. Speakers' normalisation (offset mm, gain):
#   F01: ULO +1.54 x1.32, LLO +3.33 x1.20, ULP -1.39 x7.49, LLP -4.72 x49.86, JO -28.46 x2.47
#   fsew0: ULO +2.04 x0.30, LLO +0.63 x1.41, ULP +1.23 x1.83, LLP +1.69 x0.86, JO -22.01 x2.25
#   jw11: ULO -0.85 x0.65, LLO +0.85 x2.05, ULP -0.24 x0.02, LLP -4.18 x40.33, JO -26.61 x2.97
# Fitted: the targets of the phones the recordings speak (each line names the recordings and
# their frames inside the phone). Not fitted, kept from the mapped set: LW (no recording measures
# the mouth corners in the fitted sets), every dominance coefficient (theta, c: freeing them scored
# lower held out), and every phone the recordings do not have (said on its line).
# Bilabials: Table 2 dominance and resistance 1 kept (what closes the lips at any rate); their
# lip targets could only close further. /hh hv/ keep alpha 0.3 (no lip gesture of their own).
model: cosi
shape: look-ahead
silence: pau
silence_max: 0.3
# The movement runs 10 ms ahead of the phone timings (docs/model.md, "Lead"): real lips
# lead the acoustic boundaries; the fitted targets and dominance carry most of it, and this lead
# raised the mean held-out r of the lips by 0.01 (docs/performance.md; 40 ms lowered it).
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
  aa: {ULO: 1.13, LLO: 7.96, ULP: 0.32, LLP: 0.08, LW: 0.90, JO: 15.20}   # fitted (Haskins F01 12, XRMB jw11 280 frames)
  ah: {ULO: 4.13, LLO: 6.79, ULP: -0.14, LLP: 0.01, LW: 0.90, JO: 9.43}   # fitted (MOCHA fsew0 7 frames)
  aw: {ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (a (onset))
  ay: {ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (a (onset))
  ae: {ULO: 5.03, LLO: 16.19, ULP: -0.66, LLP: -0.43, LW: 1.33, JO: 18.87}   # fitted (Haskins F01 6 frames)
  eh: {ULO: 5.92, LLO: 10.52, ULP: -0.42, LLP: -0.22, LW: 1.33, JO: 19.85}   # not in the recordings: the mapped value (E)
  ey: {ULO: 3.66, LLO: 6.51, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 13.15}   # not in the recordings: the mapped value (e)
  ax: {ULO: 2.09, LLO: 1.94, ULP: 0.16, LLP: 0.11, LW: 1.24, JO: 11.04}   # fitted (Haskins F01 9, MOCHA fsew0 11 frames)
  axr: {ULO: 3.66, LLO: 6.51, ULP: -0.35, LLP: -0.10, LW: 1.24, JO: 13.15}   # not in the recordings: the mapped value (e)
  er: {ULO: 3.76, LLO: 8.61, ULP: 0.05, LLP: 0.02, LW: 1.24, JO: 12.82}   # fitted (Haskins F01 12 frames)
  ih: {ULO: 2.44, LLO: 5.82, ULP: -0.54, LLP: -0.01, LW: 1.57, JO: 10.69}   # fitted (Haskins F01 10, MOCHA fsew0 8 frames)
  iy: {ULO: 3.68, LLO: 5.30, ULP: -0.55, LLP: -0.31, LW: 1.57, JO: 11.06}   # fitted (MOCHA fsew0 30 frames)
  y: {ULO: 3.45, LLO: 6.13, ULP: -0.60, LLP: -0.10, LW: 1.57, JO: 12.26}   # not in the recordings: the mapped value (i (palatal glide))
  ao: {ULO: 5.66, LLO: 10.06, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 18.76}   # not in the recordings: the mapped value (O)
  oy: {ULO: 5.66, LLO: 10.06, ULP: 0.75, LLP: 0.46, LW: -0.90, JO: 18.76}   # not in the recordings: the mapped value (O (onset))
  ow: {ULO: 3.43, LLO: 6.09, ULP: 0.65, LLP: 0.43, LW: -0.73, JO: 11.86}   # not in the recordings: the mapped value (o)
  uh: {ULO: 2.98, LLO: 5.30, ULP: 1.40, LLP: 0.96, LW: -2.36, JO: 9.67}   # not in the recordings: the mapped value (u)
  uw: {ULO: 2.25, LLO: 2.44, ULP: 0.24, LLP: 0.08, LW: -2.36, JO: 10.08}   # fitted (Haskins F01 28 frames)
  w: {ULO: 1.69, LLO: 0.49, ULP: 0.78, LLP: 0.74, LW: -3.31, JO: 8.45}   # fitted (MOCHA fsew0 3 frames)
  hh: {alpha: 0.3, ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it)
  hv: {alpha: 0.3, ULO: 3.88, LLO: 6.89, ULP: -0.10, LLP: -0.11, LW: 0.90, JO: 14.05}   # not in the recordings: the mapped value (glottal: the open vowel's shape with low dominance, so the neighbours shape it)
  p: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.49, LLO: -2.65, ULP: -0.11, LLP: 0.10, LW: 0.23, JO: 11.35}   # fitted (Haskins F01 9 frames)
  b: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.584, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.35, LLO: -2.40, ULP: -0.06, LLP: 0.11, LW: 1.61, JO: 10.78}   # fitted (Haskins F01 10 frames)
  m: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.34, ULP: 0.21, LLP: 0.15, LW: 0.19, JO: 10.46}   # fitted (Haskins F01 10 frames)
  em: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.386, c_fw: 0.595, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: -1.23, LLO: -2.19, ULP: -0.05, LLP: -0.03, LW: 0.19, JO: 3.50}   # not in the recordings: the mapped value (syllabic m)
  f: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: -0.49, ULP: 0.08, LLP: -2.25, LW: 1.70, JO: 10.27}   # fitted (MOCHA fsew0 7 frames)
  v: {theta_bw: 8.907, theta_fw: 3, c_bw: 0.881, c_fw: 2.072, resistance: 1, beta_bw: 0.025, beta_fw: 0.025, ULO: 0.20, LLO: 0.35, ULP: -0.05, LLP: -2.30, LW: 1.70, JO: 6.44}   # not in the recordings: the mapped value (labiodentals: the /p/ row's dominance, resistance 1)
  t: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (dentals / alveolars (Italian t row))
  d: {ULO: 2.01, LLO: 2.56, ULP: -0.18, LLP: 0.02, LW: 1.36, JO: 8.68}   # fitted (Haskins F01 4 frames)
  dx: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (flap)
  s: {ULO: 1.75, LLO: -0.52, ULP: -0.10, LLP: 0.14, LW: 1.36, JO: 8.35}   # fitted (Haskins F01 40, MOCHA fsew0 36, XRMB jw11 145 frames)
  z: {ULO: 3.17, LLO: 1.96, ULP: -0.29, LLP: -0.03, LW: 1.36, JO: 8.19}   # fitted (MOCHA fsew0 13 frames)
  th: {ULO: 3.06, LLO: 5.45, ULP: -0.15, LLP: -0.05, LW: 1.36, JO: 10.63}   # not in the recordings: the mapped value (dental fricative)
  dh: {ULO: 2.00, LLO: 0.28, ULP: 0.38, LLP: 0.21, LW: 1.36, JO: 11.62}   # fitted (Haskins F01 10, MOCHA fsew0 7 frames)
  k: {ULO: 6.69, LLO: 4.87, ULP: -0.55, LLP: 0.01, LW: 1.32, JO: 8.37}   # fitted (Haskins F01 18 frames)
  g: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 13.56}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row))
  n: {ULO: 2.39, LLO: 6.47, ULP: -0.38, LLP: -0.13, LW: 1.32, JO: 12.78}   # fitted (Haskins F01 12 frames)
  en: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 13.56}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row))
  nx: {ULO: 3.82, LLO: 6.79, ULP: -0.41, LLP: -0.24, LW: 1.32, JO: 13.56}   # not in the recordings: the mapped value (velars, nasals (Italian "k, also g, n, r" row))
  ng: {ULO: 3.52, LLO: 5.96, ULP: -0.45, LLP: 0.09, LW: 1.32, JO: 8.20}   # fitted (Haskins F01 3 frames)
  l: {ULO: 2.38, LLO: 10.83, ULP: -0.47, LLP: -0.05, LW: 1.50, JO: 11.84}   # fitted (Haskins F01 14 frames)
  el: {ULO: 5.82, LLO: 10.35, ULP: -0.41, LLP: -0.24, LW: 1.50, JO: 18.08}   # not in the recordings: the mapped value (laterals (Italian l row))
  ch: {ULO: 6.26, LLO: 0.09, ULP: 0.73, LLP: 0.27, LW: -2.07, JO: 6.52}   # fitted (Haskins F01 13 frames)
  jh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  sh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  zh: {ULO: 2.42, LLO: 4.30, ULP: 1.48, LLP: 0.95, LW: -2.07, JO: 7.92}   # not in the recordings: the mapped value (postalveolars and English r, which is lip-rounded (Italian "tS, also S" row))
  r: {ULO: 2.37, LLO: 1.32, ULP: 1.48, LLP: 0.92, LW: -2.07, JO: 10.62}   # fitted (MOCHA fsew0 10 frames)
