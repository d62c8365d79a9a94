// Errors anywhere on the page are kept for the self-test (scripts/page_check.py): script errors,
// resources that fail to load, rejected promises nobody handles, and console.error calls.
window.mcrErrors = [];
window.addEventListener("error", (e) => {
  const t = e.target;
  window.mcrErrors.push(t && t !== window ? `failed to load ${t.src || t.href || t.tagName}` : String(e.message));
}, true);
window.addEventListener("unhandledrejection", (e) => window.mcrErrors.push(`unhandled rejection: ${e.reason}`));
{
  const consoleError = console.error.bind(console);
  console.error = (...a) => { window.mcrErrors.push(`console.error: ${a.map(String).join(" ")}`); consoleError(...a); };
}
// The race replay player of a results page (docs/protocol.md#results-pages): draws a replay file
// (harness/src/replay.rs) top-down on a canvas with the env's colours and car shapes.
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("mcr-data").textContent);
  const replays = data.replays;
  const canvas = document.getElementById("mcr-canvas");
  if (!canvas) return;
  const ctx = canvas.getContext("2d");
  const ui = {
    title: document.getElementById("mcr-race-title"),
    play: document.getElementById("mcr-play"),
    speed: document.getElementById("mcr-speed"),
    slider: document.getElementById("mcr-step"),
    step: document.getElementById("mcr-step-label"),
    cars: document.getElementById("mcr-cars"),
    status: document.getElementById("mcr-status"),
    view: document.getElementById("mcr-view"),
  };
  const BACKGROUND = [0.4, 0.8, 0.4];
  const rgb = (c) => `rgb(${Math.round(c[0] * 255)}, ${Math.round(c[1] * 255)}, ${Math.round(c[2] * 255)})`;
  const sum = (a) => { let s = 0; return a.map((d) => (s += d)); };

  let cur = null; // {r, x, y, angle, score, tiles, view}
  let frame = 0;
  let playing = false;
  let last = 0;

  function load(name) {
    const r = replays[name];
    const cars = r.cars.map((c) => ({
      x: sum(c.x), y: sum(c.y), angle: sum(c.angle), score: sum(c.score), tiles: sum(c.tiles),
    }));
    // The view: the road's bounding box with a margin, y up as in the env.
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (const t of r.tiles) for (let k = 0; k < 8; k += 2) {
      lo = [Math.min(lo[0], t[k]), Math.min(lo[1], t[k + 1])];
      hi = [Math.max(hi[0], t[k]), Math.max(hi[1], t[k + 1])];
    }
    const pad = 1500;
    lo = [lo[0] - pad, lo[1] - pad];
    hi = [hi[0] + pad, hi[1] + pad];
    const scale = Math.min(canvas.width / (hi[0] - lo[0]), canvas.height / (hi[1] - lo[1]));
    const whole = {
      scale,
      cx: (lo[0] + hi[0]) / 2,
      cy: (lo[1] + hi[1]) / 2,
    };
    cur = { name, r, cars, whole, view: whole };
    ui.slider.max = r.frames - 1;
    ui.title.textContent = name;
    ui.view.innerHTML = '<option value="-1">whole track</option>' +
      r.cars.map((c, i) => `<option value="${i}">follow car ${i}</option>`).join("");
    ui.view.querySelectorAll("option").forEach((o, i) => { if (i) o.textContent += `: ${r.cars[i - 1].agent}`; });
    seek(0);
  }

  // The view of frame `k`: the whole track, or 60 units around the followed car.
  function setView(k) {
    const i = Number(ui.view.value);
    cur.view = i < 0 ? cur.whole : { scale: canvas.width / 6000, cx: cur.cars[i].x[k], cy: cur.cars[i].y[k] };
  }

  // Env coordinates (1/100 units, as the replay stores them) to canvas pixels.
  function toCanvas(x, y) {
    const v = cur.view;
    return [canvas.width / 2 + (x - v.cx) * v.scale, canvas.height / 2 - (y - v.cy) * v.scale];
  }

  function poly(pts, color) {
    ctx.beginPath();
    pts.forEach((p, i) => (i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1])));
    ctx.closePath();
    ctx.fillStyle = color;
    ctx.fill();
  }

  function quad(q) {
    return [0, 2, 4, 6].map((k) => toCanvas(q[k], q[k + 1]));
  }

  // A point of the car's own frame (env units) to canvas pixels at the car's pose.
  function carPoint(c, k, p) {
    const a = c.angle[k] / 1000, s = Math.sin(a), co = Math.cos(a);
    return toCanvas(c.x[k] + 100 * (co * p[0] - s * p[1]), c.y[k] + 100 * (s * p[0] + co * p[1]));
  }

  function draw() {
    const r = cur.r, k = frame;
    setView(k);
    ctx.fillStyle = rgb(BACKGROUND);
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    r.tiles.forEach((t, i) => poly(quad(t), rgb([r.tile_shade[i], r.tile_shade[i], r.tile_shade[i]])));
    r.kerbs.forEach(([q, c]) => poly(quad(q), rgb(c)));
    cur.cars.forEach((c, i) => {
      const [hw, hl] = r.wheel_half;
      for (const w of r.wheels) {
        poly([[-hw, -hl], [hw, -hl], [hw, hl], [-hw, hl]].map((p) => carPoint(c, k, [w[0] + p[0], w[1] + p[1]])), "rgb(0, 0, 0)");
      }
      for (const h of r.hull) poly(h.map((p) => carPoint(c, k, p)), rgb(r.cars[i].color));
    });
    // Standings at this step: most tiles first, then the higher score.
    const order = cur.cars.map((c, i) => i).sort((a, b) =>
      cur.cars[b].tiles[k] - cur.cars[a].tiles[k] || cur.cars[b].score[k] - cur.cars[a].score[k]);
    ui.cars.innerHTML = "";
    r.cars.forEach((car, i) => {
      const row = document.createElement("tr");
      const done = k === r.frames - 1;
      const score = done ? car.final_score.toFixed(1) : (cur.cars[i].score[k] / 10).toFixed(1);
      row.innerHTML = `<td><span class="swatch" style="background:${rgb(car.color)}"></span></td>` +
        `<td class="agent"></td><td>${order.indexOf(i) + 1}</td><td>${score}</td><td>${cur.cars[i].tiles[k]} / ${r.tiles.length}</td>`;
      row.querySelector(".agent").textContent = car.agent;
      ui.cars.appendChild(row);
    });
    ui.step.textContent = `step ${k} of ${r.frames - 1}`;
    ui.slider.value = k;
    const end = k === r.frames - 1;
    ui.status.textContent = !end ? "" : r.winner === null ? "finish: a draw" : `finish: ${r.cars[r.winner].agent} wins`;
  }

  function seek(k) {
    frame = Math.max(0, Math.min(cur.r.frames - 1, k));
    draw();
  }

  function tick(t) {
    if (!playing) return;
    const fps = 50 * Number(ui.speed.value);
    const n = Math.floor(((t - last) / 1000) * fps);
    if (n > 0) {
      last = t;
      seek(frame + n);
      if (frame === cur.r.frames - 1) {
        playing = false;
        ui.play.textContent = "play";
      }
    }
    requestAnimationFrame(tick);
  }

  ui.play.addEventListener("click", () => {
    playing = !playing;
    ui.play.textContent = playing ? "pause" : "play";
    if (playing) {
      if (frame === cur.r.frames - 1) seek(0);
      last = performance.now();
      requestAnimationFrame(tick);
    }
  });
  ui.slider.addEventListener("input", () => seek(Number(ui.slider.value)));
  ui.view.addEventListener("change", () => draw());
  document.querySelectorAll("[data-replay]").forEach((b) =>
    b.addEventListener("click", () => {
      load(b.dataset.replay);
      canvas.scrollIntoView({ behavior: "smooth", block: "center" });
    }));
  // For tests and scripts: load a replay, seek a step, and map env coordinates to pixels.
  window.mcrPlayer = {
    load, seek,
    pixelOf: (car) => {
      const c = cur.cars[car];
      return toCanvas(c.x[frame], c.y[frame]);
    },
  };
  // `#selftest&step=K&probes=V,X,Y;…`: for each car i of the first replay at step K, follow it
  // and read the canvas pixels at its hull origin and at every probe of view V = i
  // (scripts/page_check.py computes the probes from the replay file on its own: points of the
  // cars' noses and the other cars' hull origins); the result goes into the DOM as JSON (chromium
  // --dump-dom).
  function selftest(k, probes) {
    const name = data.first;
    const out = { errors: window.mcrErrors, replay: name, step: k, cars: [] };
    const px = (x, y) => Array.from(ctx.getImageData(Math.floor(x), Math.floor(y), 1, 1).data.slice(0, 3));
    if (name) {
      load(name);
      cur.r.cars.forEach((car, i) => {
        ui.view.value = String(i);
        seek(k);
        const [ox, oy] = window.mcrPlayer.pixelOf(i);
        const mine = probes.filter((p) => p[0] === i).map((p) => ({ at: [p[1], p[2]], rgb: px(p[1], p[2]) }));
        out.cars.push({ agent: car.agent, origin: px(ox, oy), probes: mine,
          color: car.color.map((c) => Math.round(c * 255)) });
      });
      out.step = frame;
    }
    const pre = document.createElement("pre");
    pre.id = "mcr-selftest";
    pre.textContent = JSON.stringify(out);
    document.body.appendChild(pre);
  }

  // A link can open a race at a step and a view: index.html#replay=NAME&step=K&view=C.
  const names = Object.keys(replays);
  const want = new URLSearchParams(location.hash.slice(1));
  if (names.length) {
    load(replays[want.get("replay")] ? want.get("replay") : data.first);
    if (want.has("view")) ui.view.value = want.get("view");
    seek(Number(want.get("step") || 0));
  }
  if (want.has("selftest")) {
    const probes = (want.get("probes") || "").split(";").filter((p) => p).map((p) => p.split(",").map(Number));
    // After the load event, so errors of anything after this script count too.
    window.addEventListener("load", () => setTimeout(() => selftest(Number(want.get("step") || 50), probes), 0));
  }
})();
