// animatronic preview: draws the mouth(s) from the embedded channels, in time with the voice.
// The outlines follow animatronic/preview/mouth.py formula for formula (a test compares them).
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("preview-data").textContent);
  const G = D.geometry;
  const CH = ["ULO", "LLO", "ULP", "LLP", "LW", "JO"];
  const EPS = 1e-6;  // t * rate lands just below an integer often enough (0.29 * 100 = 28.999...)

  function rect(x0, y0, x1, y1) {
    return [["M", [x0, y0]], ["L", [x1, y0]], ["L", [x1, y1]], ["L", [x0, y1]], ["Z", []]];
  }

  function mouthPaths(values) {
    const v = {};
    for (const c of CH) v[c] = (c in values) ? Number(values[c]) : 0.0;
    const w = Math.max(G.min_half_width, G.half_width + v.LW / 2.0);
    let top = v.ULO, bottom = -v.LLO;
    if (top < bottom) { top = bottom = (top + bottom) / 2.0; }
    const mid = (top + bottom) / 2.0;
    const upper = Math.max(G.min_lip, G.upper_lip + G.protrusion_gain * v.ULP);
    const lower = Math.max(G.min_lip, G.lower_lip + G.protrusion_gain * v.LLP);
    const jaw = v.JO;
    function inner(y, sign) {
      const a = sign * w, b = -sign * w, bend = mid + (y - mid) * 0.9;
      return [["C", [a - sign * 0.3 * w, bend, sign * 0.45 * w, y, 0.0, y]],
              ["C", [-sign * 0.45 * w, y, b + sign * 0.3 * w, bend, b, mid]]];
    }
    const opening = [["M", [-w, mid]]].concat(inner(top, -1.0), inner(bottom, 1.0), [["Z", []]]);
    const peak = top + upper, dip = top + upper - G.bow_dip;
    const upperLip = [
      ["M", [-w - 1.0, mid]],
      ["C", [-w + 0.2 * w, mid + upper * 0.8, -0.55 * w, peak, -0.28 * w, peak]],
      ["C", [-0.15 * w, peak, -0.06 * w, dip, 0.0, dip]],
      ["C", [0.06 * w, dip, 0.15 * w, peak, 0.28 * w, peak]],
      ["C", [0.55 * w, peak, w - 0.2 * w, mid + upper * 0.8, w + 1.0, mid]],
      ["L", [w, mid]],
    ].concat(inner(top, 1.0), [["Z", []]]);
    const low = bottom - lower;
    const lowerLip = [
      ["M", [w + 1.0, mid]],
      ["C", [w - 0.15 * w, mid - lower * 0.9, 0.5 * w, low, 0.0, low]],
      ["C", [-0.5 * w, low, -w + 0.15 * w, mid - lower * 0.9, -w - 1.0, mid]],
      ["L", [-w, mid]],
    ].concat(inner(bottom, -1.0), [["Z", []]]);
    const tw = G.teeth_half_width, edgeUp = G.upper_teeth_edge;
    const edgeLow = G.lower_teeth_rest - G.lower_teeth_jaw * jaw;
    const chin = G.chin - jaw, jw = G.jaw_half_width;
    const face = [
      ["M", [-jw, G.view_top + 5.0]], ["L", [-jw, 8.0]],
      ["C", [-jw, -22.0 - 0.5 * jaw, -18.0, chin, 0.0, chin]],
      ["C", [18.0, chin, jw, -22.0 - 0.5 * jaw, jw, 8.0]],
      ["L", [jw, G.view_top + 5.0]], ["Z", []],
    ];
    return {face: face, opening: opening, upper_teeth: rect(-tw, edgeUp, tw, edgeUp + 12.0),
            lower_teeth: rect(-0.9 * tw, edgeLow - 12.0, 0.9 * tw, edgeLow),
            upper_lip: upperLip, lower_lip: lowerLip};
  }

  function profilePaths(values) {
    const v = {};
    for (const c of CH) v[c] = (c in values) ? Number(values[c]) : 0.0;
    let top = v.ULO, bottom = -v.LLO;
    if (top < bottom) { top = bottom = (top + bottom) / 2.0; }
    const upper = Math.max(G.min_lip, G.upper_lip + G.protrusion_gain * v.ULP);
    const lower = Math.max(G.min_lip, G.lower_lip + G.protrusion_gain * v.LLP);
    const fu = G.upper_lip_front + v.ULP, fl = G.lower_lip_front + v.LLP;
    const jaw = v.JO;
    const chinX = 1.0 - 0.25 * jaw, chinY = G.chin - jaw;
    const sx = 0.5 * v.LLP - 1.0 - 0.1 * jaw, sy = bottom - lower - 4.0;
    const back = G.side_left, edge = G.view_top + 5.0;
    const face = [
      ["M", [back, edge]], ["L", [5.0, edge]], ["C", [7.0, 38.0, 14.0, 31.0, 14.5, 27.5]],
      ["C", [15.0, 24.5, 12.0, 23.0, 9.0, 22.8]], ["C", [6.0, 22.6, 3.5, 21.5, 2.5, 19.0]],
      ["L", [1.5, top + upper]], ["L", [0.0, (top + bottom) / 2.0]],
      ["L", [1.0 + 0.5 * v.LLP, bottom - lower]],
      ["C", [sx + 0.5, bottom - lower - 1.5, sx, sy + 1.0, sx, sy]],
      ["C", [sx + 1.5, sy - 3.0, chinX + 3.5, chinY + 8.0, chinX + 3.0, chinY + 3.5]],
      ["C", [chinX + 2.5, chinY + 0.5, chinX - 1.0, chinY - 0.5, chinX - 5.0, chinY]],
      ["L", [back, chinY + 4.0]], ["Z", []],
    ];
    const opening = [["M", [fu - 2.5, top]], ["L", [-1.0, top - 0.4 * (top - bottom)]],
                     ["L", [-1.0, bottom + 0.4 * (top - bottom)]], ["L", [fl - 2.5, bottom]], ["Z", []]];
    function lip(border, front, height, edgeY, sign) {
      return [["M", [border, edgeY + sign * height]],
              ["C", [front - 0.5, edgeY + sign * height, front, edgeY + sign * 0.6 * height,
                     front, edgeY + sign * 0.4 * height]],
              ["C", [front, edgeY + sign * 0.1 * height, front - 1.0, edgeY, front - 2.5, edgeY]],
              ["L", [-3.0, edgeY]], ["Z", []]];
    }
    return {side_face: face, side_opening: opening,
            side_upper_lip: lip(1.5, fu, upper, top, 1.0),
            side_lower_lip: lip(1.0 + 0.5 * v.LLP, fl, lower, bottom, -1.0)};
  }

  // y is up in the geometry, down in SVG.
  function svgPath(outline) {
    let d = "";
    for (const [op, xy] of outline) {
      d += op;
      for (let i = 0; i < xy.length; i += 2) d += " " + xy[i].toFixed(3) + " " + (-xy[i + 1]).toFixed(3);
      d += " ";
    }
    return d.trim();
  }

  const faces = D.faces.map(function (f, i) {
    const svg = document.getElementById("face-" + i), side = document.getElementById("side-" + i);
    const parts = {};
    for (const name of ["face", "opening", "opening-clip", "upper_teeth", "lower_teeth", "upper_lip",
                        "lower_lip"]) parts[name] = svg.querySelector("." + name);
    for (const name of ["side_face", "side_opening", "side_upper_lip", "side_lower_lip"])
      parts[name] = side.querySelector("." + name);
    return {svg: svg, parts: parts, values: f.values, readout: document.getElementById("readout-" + i)};
  });

  function frameAt(t) {
    const k = Math.floor((t - D.t0) * D.rate + EPS);
    return Math.min(Math.max(k, 0), D.frames - 1);
  }

  function valuesAt(face, k) {
    const out = {};
    for (const c of CH) if (face.values[c]) out[c] = face.values[c][k];
    return out;
  }

  function segmentAt(t) {
    for (const s of D.segments) if (t >= s.start && t < s.end) return s;
    return null;
  }

  const cursor = document.getElementById("cursor");
  const timelineBox = document.getElementById("timeline-box");
  // A timeline longer than the view scrolls: keep the cursor in sight, a third in from the left.
  function follow(fraction) {
    const box = timelineBox;
    if (!box || box.scrollWidth <= box.clientWidth) return;
    const px = fraction * box.scrollWidth, margin = box.clientWidth / 10;
    if (px < box.scrollLeft + margin || px > box.scrollLeft + box.clientWidth - margin)
      box.scrollLeft = Math.max(0, px - box.clientWidth / 3);
  }
  const scrub = document.getElementById("scrub");
  const clock = document.getElementById("clock");
  const phone = document.getElementById("phone");
  let shown = -1;

  function draw(t) {
    const k = frameAt(t);
    const state = {t: t, frame: k, faces: []};
    for (const face of faces) {
      const v = valuesAt(face, k);
      const paths = Object.assign(mouthPaths(v), profilePaths(v));
      for (const name in paths) if (face.parts[name]) face.parts[name].setAttribute("d", svgPath(paths[name]));
      face.parts["opening-clip"].setAttribute("d", svgPath(paths.opening));
      const la = Math.max(0, (v.ULO || 0) + (v.LLO || 0));
      face.readout.textContent = (la > 0.05 ? "lips open " + la.toFixed(1) + " mm" : "lips closed") +
        " \u00b7 jaw " + (v.JO || 0).toFixed(1) + " mm";
      face.readout.classList.toggle("closed", !(la > 0.05));
      state.faces.push({values: v, aperture_mm: la});
    }
    const x = (t / D.duration) * 100;
    cursor.setAttribute("x1", x + "%"); cursor.setAttribute("x2", x + "%");
    follow(x / 100);
    clock.textContent = t.toFixed(2) + " / " + D.duration.toFixed(2) + " s";
    const s = segmentAt(t);
    phone.textContent = s ? ("/" + s.label + "/" + (s.closure ? "  " + s.closure + " closure" : "")) : "";
    phone.className = s && s.closure ? "closure" : "";
    shown = k;
    state.segment = s;
    return state;
  }

  // The clock: the audio element when there is a voice, else the page's own timer.
  const audio = document.getElementById("voice");
  let rate = 1.0, playing = false, timerStart = 0, timerOrigin = 0, current = 0;
  function now() {
    if (audio) return audio.currentTime;
    return playing ? Math.min(D.duration, timerOrigin + (performance.now() - timerStart) / 1000 * rate) : current;
  }
  const playButton = document.getElementById("play");
  function setPlaying(p) {
    playing = p;
    playButton.textContent = p ? "❚❚ pause" : "▶ play";
    if (p) requestAnimationFrame(tick);
  }
  function tick() {
    if (!playing) return;
    const t = now();
    current = t;
    draw(t);
    scrub.value = t;
    if (!audio && t >= D.duration) { setPlaying(false); return; }
    requestAnimationFrame(tick);
  }
  playButton.addEventListener("click", function () {
    if (audio) {
      if (audio.paused) { if (audio.ended) audio.currentTime = 0; audio.play(); } else audio.pause();
    } else if (playing) { current = now(); setPlaying(false); }
    else { if (current >= D.duration) current = 0; timerOrigin = current; timerStart = performance.now(); setPlaying(true); }
  });
  if (audio) {
    audio.addEventListener("play", function () { setPlaying(true); });
    audio.addEventListener("pause", function () { setPlaying(false); draw(audio.currentTime); });
    audio.addEventListener("ended", function () { setPlaying(false); draw(audio.currentTime); });
  }
  for (const b of document.querySelectorAll("button.rate")) {
    b.addEventListener("click", function () {
      rate = Number(b.dataset.rate);
      if (audio) audio.playbackRate = rate;
      else if (playing) { timerOrigin = now(); timerStart = performance.now(); }
      for (const o of document.querySelectorAll("button.rate")) o.classList.toggle("on", o === b);
    });
  }

  function seek(t) {
    t = Math.min(Math.max(Number(t), 0), D.duration);
    current = t;
    if (audio) audio.currentTime = t;
    timerOrigin = t; timerStart = performance.now();
    scrub.value = t;
    return draw(t);
  }
  scrub.addEventListener("input", function () { seek(Number(scrub.value)); });
  document.getElementById("timeline").addEventListener("click", function (e) {
    const box = e.currentTarget.getBoundingClientRect();
    seek((e.clientX - box.left) / box.width * D.duration);
  });

  window.seek = seek;
  window.mouthPaths = mouthPaths;
  window.profilePaths = profilePaths;
  window.previewData = D;
  draw(0);
  window.previewReady = true;
})();
