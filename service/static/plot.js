// Bode plots drawn as SVG: a logarithmic frequency axis, lines, points with error
// bars and shaded bands; drag (or + and -) to zoom, hover (or the arrow keys) to read.
// Drawn here rather than with a vendored library: a few hundred lines cover what the
// page needs, with nothing to fetch and nothing to keep up to date.

const NS = "http://www.w3.org/2000/svg";
const MARGIN = { left: 58, right: 12, top: 10, bottom: 30 };

function node(name, attributes = {}, parent = null) {
  const element = document.createElementNS(NS, name);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  if (parent) parent.appendChild(element);
  return element;
}

// Round numbers 1, 2 or 5 times a power of ten between lo and hi, about n of them.
export function niceTicks(lo, hi, n = 5) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / n;
  const power = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  }
  return ticks;
}

function logTicks(lo, hi) {
  const ticks = [];
  const decades = Math.log10(hi / lo);
  const steps = decades > 6 ? [1] : [1, 2, 5];
  for (let e = Math.floor(Math.log10(lo)); e <= Math.ceil(Math.log10(hi)); e += 1) {
    for (const m of steps) {
      const t = m * 10 ** e;
      if (t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9)) ticks.push(t);
    }
  }
  return ticks;
}

export function formatNumber(value, digits = 4) {
  if (value === null || value === undefined || Number.isNaN(value)) return "–";
  if (!Number.isFinite(value)) return value > 0 ? "∞" : "−∞";
  const magnitude = Math.abs(value);
  if (magnitude !== 0 && (magnitude >= 1e5 || magnitude < 1e-3)) {
    return value.toExponential(digits - 1).replace("e+", "e");
  }
  return Number(value.toPrecision(digits)).toString();
}

// A frequency range [lo, hi] moved and shrunk to lie within extent (never wider).
export function clamp([lo, hi], [min, max]) {
  if (!(lo > 0 && hi > lo && Number.isFinite(hi))) return null;
  const span = Math.min(Math.log10(hi / lo), Math.log10(max / min));
  let a = Math.max(Math.log10(lo), Math.log10(min));
  a = Math.min(a, Math.log10(max) - span);
  const b = a + span;
  return span >= Math.log10(max / min) - 1e-12 ? null : [10 ** a, 10 ** b];
}

function nearest(xs, x) {
  let lo = 0;
  let hi = xs.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (xs[mid] < x) lo = mid; else hi = mid;
  }
  return Math.abs(Math.log(xs[lo] / x)) < Math.abs(Math.log(xs[hi] / x)) ? lo : hi;
}

// Plots that share one frequency range: zooming one zooms all.
export class LinkedRange {
  constructor() {
    this.plots = [];
    this.range = null;
  }

  add(plot) {
    this.plots.push(plot);
    plot.link = this;
  }

  full() {
    let lo = Infinity;
    let hi = -Infinity;
    for (const plot of this.plots) {
      const [a, b] = plot.extent();
      lo = Math.min(lo, a);
      hi = Math.max(hi, b);
    }
    return Number.isFinite(lo) ? [lo, hi] : [0.1, 10];
  }

  // Zoom to range (null: the whole extent), kept within the extent of the data.
  set(range) {
    this.range = range && clamp(range, this.full());
    for (const plot of this.plots) plot.render();
  }

  current() {
    return this.range || this.full();
  }
}

export class Plot {
  // element: the container; ylabel: the axis title; unit: appended to read-outs.
  constructor(element, { ylabel, unit = "" }) {
    this.element = element;
    this.ylabel = ylabel;
    this.unit = unit;
    this.layers = { bands: [], lines: [], points: [] };
    this.link = null;
    this.cursor = null;
    element.tabIndex = 0;
    element.addEventListener("keydown", (event) => this.onKey(event));
    new ResizeObserver(() => this.render()).observe(element);
    this.fixed = null;
  }

  // layers: {bands: [{x, lo, hi, color, label}], lines: [{x, y, color, label, dash}],
  //          points: [{x, y, lo, hi, color, label}]}
  // render: false when linked plots are all given new layers before one render.
  set(layers, { render = true } = {}) {
    this.layers = { bands: [], lines: [], points: [], ...layers };
    this.element.dataset.series = String(this.layers.lines.length + this.layers.points.length);
    if (render) this.render();
  }

  extent() {
    const xs = [...this.layers.lines, ...this.layers.points, ...this.layers.bands]
      .flatMap((s) => [s.x[0], s.x[s.x.length - 1]])
      .filter((x) => x > 0);
    return xs.length ? [Math.min(...xs), Math.max(...xs)] : [0.1, 10];
  }

  range() {
    return this.link ? this.link.current() : this.fixed || this.extent();
  }

  yRange([x0, x1]) {
    let lo = Infinity;
    let hi = -Infinity;
    const take = (x, ys) => {
      for (let i = 0; i < x.length; i += 1) {
        if (x[i] >= x0 && x[i] <= x1) {
          for (const y of ys) {
            const v = y[i];
            if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
          }
        }
      }
    };
    for (const s of this.layers.lines) take(s.x, [s.y]);
    for (const s of this.layers.points) take(s.x, [s.y, s.lo || [], s.hi || []]);
    for (const s of this.layers.bands) take(s.x, [s.lo, s.hi]);
    if (!Number.isFinite(lo)) return [-1, 1];
    const pad = (hi - lo) * 0.06 || Math.max(Math.abs(hi) * 0.1, 1);
    return [lo - pad, hi + pad];
  }

  render() {
    const width = Math.max(this.element.clientWidth, 200);
    const height = Math.max(this.element.clientHeight, 120);
    const [x0, x1] = this.range();
    const [y0, y1] = this.yRange([x0, x1]);
    const w = width - MARGIN.left - MARGIN.right;
    const h = height - MARGIN.top - MARGIN.bottom;
    const lx0 = Math.log10(x0);
    const lx1 = Math.log10(x1);
    const sx = (x) => MARGIN.left + ((Math.log10(x) - lx0) / (lx1 - lx0 || 1)) * w;
    const sy = (y) => MARGIN.top + (1 - (y - y0) / (y1 - y0 || 1)) * h;
    this.scale = { sx, x0, x1, w, lx0, lx1 };
    const svg = node("svg", { width, height, viewBox: `0 0 ${width} ${height}` });
    this.axes(svg, { x0, x1, y0, y1, sx, sy, w, h });
    const clip = `clip-${Math.random().toString(36).slice(2)}`;
    node("rect", { x: MARGIN.left, y: MARGIN.top, width: w, height: h },
      node("clipPath", { id: clip }, node("defs", {}, svg)));
    const body = node("g", { "clip-path": `url(#${clip})` }, svg);
    for (const band of this.layers.bands) this.drawBand(body, band, sx, sy);
    for (const series of this.layers.points) this.drawPoints(body, series, sx, sy);
    for (const series of this.layers.lines) this.drawLine(body, series, sx, sy);
    this.overlay(svg, { sx, sy, w, h });
    this.element.replaceChildren(svg);
  }

  axes(svg, { x0, x1, y0, y1, sx, sy, w, h }) {
    const grid = node("g", { class: "grid" }, svg);
    for (const t of logTicks(x0, x1)) {
      const x = sx(t);
      node("line", { x1: x, x2: x, y1: MARGIN.top, y2: MARGIN.top + h }, grid);
      node("text", { x, y: MARGIN.top + h + 16, "text-anchor": "middle" }, grid).textContent =
        formatNumber(t, 3);
    }
    for (const t of niceTicks(y0, y1)) {
      const y = sy(t);
      node("line", { x1: MARGIN.left, x2: MARGIN.left + w, y1: y, y2: y }, grid);
      node("text", { x: MARGIN.left - 6, y: y + 4, "text-anchor": "end" }, grid).textContent =
        formatNumber(t, 3);
    }
    node("rect", { class: "frame", x: MARGIN.left, y: MARGIN.top, width: w, height: h }, svg);
    node("text", { class: "axis-title", x: MARGIN.left + w, y: MARGIN.top + h + 28,
      "text-anchor": "end" }, svg).textContent = "frequency [Hz]";
    node("text", { class: "axis-title", x: 12, y: MARGIN.top + h / 2,
      transform: `rotate(-90 12 ${MARGIN.top + h / 2})`, "text-anchor": "middle" }, svg)
      .textContent = this.ylabel;
  }

  drawLine(parent, series, sx, sy) {
    let d = "";
    let pen = "M";
    for (let i = 0; i < series.x.length; i += 1) {
      const y = series.y[i];
      if (!Number.isFinite(y)) { pen = "M"; continue; }
      d += `${pen}${sx(series.x[i]).toFixed(1)},${sy(y).toFixed(1)}`;
      pen = "L";
    }
    node("path", { d, class: "line", stroke: series.color, "data-label": series.label,
      "stroke-dasharray": series.dash || "" }, parent);
  }

  drawBand(parent, band, sx, sy) {
    const upper = band.x.map((x, i) => `${sx(x).toFixed(1)},${sy(band.hi[i]).toFixed(1)}`);
    const lower = band.x.map((x, i) => `${sx(x).toFixed(1)},${sy(band.lo[i]).toFixed(1)}`);
    node("path", { d: `M${upper.join("L")}L${lower.reverse().join("L")}Z`, class: "band",
      fill: band.color, "data-label": band.label }, parent);
  }

  drawPoints(parent, series, sx, sy) {
    const group = node("g", { class: "points", fill: series.color, stroke: series.color,
      "data-label": series.label }, parent);
    for (let i = 0; i < series.x.length; i += 1) {
      const x = sx(series.x[i]);
      if (series.lo && series.hi) {
        node("line", { x1: x, x2: x, y1: sy(series.lo[i]), y2: sy(series.hi[i]),
          class: "error-bar" }, group);
      }
      node("circle", { cx: x, cy: sy(series.y[i]), r: 2 }, group);
    }
  }

  // The hover read-out and the drag-to-zoom rectangle.
  overlay(svg, { sx, sy, w, h }) {
    const hit = node("rect", { class: "hit", x: MARGIN.left, y: MARGIN.top, width: w,
      height: h }, svg);
    const cursor = node("line", { class: "cursor", y1: MARGIN.top, y2: MARGIN.top + h,
      visibility: "hidden" }, svg);
    const selection = node("rect", { class: "selection", y: MARGIN.top, height: h,
      visibility: "hidden" }, svg);
    let dragFrom = null;
    const toX = (event) => {
      const box = svg.getBoundingClientRect();
      return Math.min(Math.max(event.clientX - box.left, MARGIN.left), MARGIN.left + w);
    };
    hit.addEventListener("pointerdown", (event) => {
      dragFrom = toX(event);
      hit.setPointerCapture(event.pointerId);
    });
    hit.addEventListener("pointermove", (event) => {
      const x = toX(event);
      this.showCursor(this.frequencyAt(x), cursor);
      if (dragFrom !== null) {
        selection.setAttribute("x", Math.min(dragFrom, x));
        selection.setAttribute("width", Math.abs(x - dragFrom));
        selection.setAttribute("visibility", "visible");
      }
    });
    hit.addEventListener("pointerup", (event) => {
      const x = toX(event);
      if (dragFrom !== null && Math.abs(x - dragFrom) > 6) {
        const a = this.frequencyAt(Math.min(dragFrom, x));
        const b = this.frequencyAt(Math.max(dragFrom, x));
        this.zoom([a, b]);
      }
      dragFrom = null;
      selection.setAttribute("visibility", "hidden");
    });
    hit.addEventListener("pointerleave", () => this.hideCursor(cursor));
    hit.addEventListener("dblclick", () => this.zoom(null));
    this.cursorLine = cursor;
    if (this.cursor !== null) this.showCursor(this.cursor, cursor);
    this.sy = sy;
  }

  frequencyAt(px) {
    const { lx0, lx1, w } = this.scale;
    return 10 ** (lx0 + ((px - MARGIN.left) / w) * (lx1 - lx0));
  }

  zoom(range) {
    if (this.link) this.link.set(range);
    else { this.fixed = range && clamp(range, this.extent()); this.render(); }
  }

  showCursor(f, line) {
    this.cursor = f;
    const x = this.scale.sx(f);
    line.setAttribute("x1", x);
    line.setAttribute("x2", x);
    line.setAttribute("visibility", "visible");
    const parts = [`f = ${formatNumber(f, 3)} Hz`];
    for (const s of [...this.layers.points, ...this.layers.lines]) {
      const i = nearest(s.x, f);
      parts.push(`${s.label}: ${formatNumber(s.y[i], 4)}${this.unit}`);
    }
    this.element.title = parts.join("\n");
    this.element.dataset.readout = parts.join("; ");
    let tip = this.element.parentElement.querySelector(`.readout[data-for="${this.element.id}"]`);
    if (!tip) {
      tip = document.createElement("div");
      tip.className = "readout";
      tip.dataset.for = this.element.id;
      tip.setAttribute("aria-live", "polite");
      this.element.after(tip);
    }
    tip.textContent = parts.join("   ");
  }

  hideCursor(line) {
    this.cursor = null;
    line.setAttribute("visibility", "hidden");
  }

  onKey(event) {
    const [x0, x1] = this.range();
    const l0 = Math.log10(x0);
    const l1 = Math.log10(x1);
    const span = l1 - l0;
    const mid = (l0 + l1) / 2;
    const keys = {
      "+": [mid - span / 4, mid + span / 4],
      "=": [mid - span / 4, mid + span / 4],
      "-": [mid - span, mid + span],
      ArrowLeft: [l0 - span / 10, l1 - span / 10],
      ArrowRight: [l0 + span / 10, l1 + span / 10],
    };
    if (event.key === "0") { this.zoom(null); event.preventDefault(); return; }
    if (event.key === "ArrowUp" || event.key === "ArrowDown") {
      const f = this.cursor ?? 10 ** mid;
      const step = (event.key === "ArrowUp" ? 1 : -1) * span / 50;
      this.showCursor(10 ** (Math.log10(f) + step), this.cursorLine);
      event.preventDefault();
      return;
    }
    if (keys[event.key]) {
      const [a, b] = keys[event.key];
      this.zoom([10 ** a, 10 ** b]);
      event.preventDefault();
    }
  }
}
