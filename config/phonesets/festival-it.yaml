# Festival Italian (voices pc_diphone, lp_diphone; ISTC Padova) -> config/params/it.yaml.
#
# The shipped Italian parameter set is written in Festival's own Italian labels, so this map is
# the identity on the 41 phones (docs/tts.md), plus the silence spellings other Italian tools use.
# Vowels: i e E a o O u (e o closed, E O open); a trailing 1 marks the stressed vowel.
# Semivowels j w; stops p t k b d g; fricatives f s S v z Z; affricates ts tS dz dZ;
# nasals m n J (gn) ng (velar) nf (labiodental); liquids l L (gli) r; silence #.
name: festival-it
target: it
map:
  "#": "#"
  pau: "#"
  sil: "#"
  _: "#"
  a: a
  e: e
  E: E
  i: i
  o: o
  O: O
  u: u
  a1: a1
  e1: e1
  E1: E1
  i1: i1
  o1: o1
  O1: O1
  u1: u1
  j: j
  w: w
  p: p
  t: t
  k: k
  b: b
  d: d
  g: g
  f: f
  s: s
  S: S
  v: v
  z: z
  Z: Z
  ts: ts
  tS: tS
  dz: dz
  dZ: dZ
  m: m
  n: n
  J: J
  ng: ng
  nf: nf
  l: l
  L: L
  r: r
