// Predict: sliders and fields for one suspension, its Bode plot and derived figures
// redrawn through POST v1/predict as they move.

import { $, ApiError, api, clearErrors, showProblem } from "./api.js";
import { LinkedRange, Plot, formatNumber } from "./plot.js";
import { COLORS, CURVE_POINTS, DERIVED_UNITS, NAMES, figureTable } from "./view.js";

// Each slider: its range, and whether it moves on a log scale.
const SLIDERS = {
  alpha: { lo: 0.05, hi: 10, log: true, text: "alpha: bag over reservoir volume" },
  beta1: { lo: -0.5, hi: 1, log: false, text: "beta1: effective-area stiffness over k" },
  beta2: { lo: 0.2, hi: 50, log: true, text: "beta2: rubber spring over k" },
  xi1: { lo: 0.01, hi: 2, log: true, text: "xi1: orifice damping" },
  xi2: { lo: 0.01, hi: 2, log: true, text: "xi2: rubber-spring damping" },
};
const STEPS = 1000;

export class Predictor {
  constructor() {
    this.range = new LinkedRange();
    this.magnitude = new Plot($("predict-magnitude"), { ylabel: "|H| [dB]", unit: " dB" });
    this.phase = new Plot($("predict-phase"), { ylabel: "phase [deg]", unit: "°" });
    this.range.add(this.magnitude);
    this.range.add(this.phase);
    this.busy = false;
    this.again = false;
    this.exact = {};
    this.build({ alpha: 0.6, beta1: 0.1, beta2: 4, xi1: 0.2, xi2: 0.3 });
    for (const id of ["p-mass", "p-stiffness"]) {
      $(id).addEventListener("input", () => { if ($(id).value.trim() !== "") this.request(); });
    }
  }

  build(values) {
    const box = $("sliders");
    for (const [name, s] of Object.entries(SLIDERS)) {
      const wrap = document.createElement("div");
      wrap.className = "slider";
      wrap.innerHTML = `<label for="s-${name}">${s.text}</label>
        <input id="s-${name}" type="range" min="0" max="${STEPS}" step="1" aria-describedby="s-${name}-error">
        <input id="s-${name}-value" type="number" step="any" aria-label="${name} value">
        <p class="error" id="s-${name}-error" role="alert"></p>`;
      box.appendChild(wrap);
      $(`s-${name}`).addEventListener("input", () => {
        delete this.exact[name];
        this.show(name);
        this.request();
      });
      $(`s-${name}-value`).addEventListener("change", () => {
        const text = $(`s-${name}-value`).value.trim();
        if (text === "" || !Number.isFinite(Number(text))) {
          this.show(name); // an empty or unreadable field goes back to the value in use
          return;
        }
        this.setValues({ [name]: Number(text) });
        this.request();
      });
    }
    this.setValues(values);
  }

  // A value typed (or set from a fit) is kept exactly; a slider's position is rounded.
  value(name) {
    if (name in this.exact) return this.exact[name];
    const s = SLIDERS[name];
    const t = Number($(`s-${name}`).value) / STEPS;
    const v = s.log ? s.lo * (s.hi / s.lo) ** t : s.lo + (s.hi - s.lo) * t;
    return Number(v.toPrecision(3));
  }

  setValues(values) {
    for (const [name, v] of Object.entries(values)) {
      const s = SLIDERS[name];
      const clamped = Math.min(Math.max(v, s.lo), s.hi);
      const t = s.log ? Math.log(clamped / s.lo) / Math.log(s.hi / s.lo) : (clamped - s.lo) / (s.hi - s.lo);
      $(`s-${name}`).value = String(Math.round(t * STEPS));
      this.exact[name] = v;
      this.show(name);
    }
  }

  show(name) {
    const v = this.value(name);
    $(`s-${name}-value`).value = String(v);
    $(`s-${name}`).setAttribute("aria-valuetext", formatNumber(v, 4));
  }

  body() {
    return { parameters: Object.fromEntries(NAMES.map((n) => [n, this.value(n)])),
      mass: Number($("p-mass").value), stiffness: Number($("p-stiffness").value),
      grid: { start_hz: 0.1, stop_hz: 10, points: CURVE_POINTS, spacing: "log" } };
  }

  // Latest wins: one request in flight, the newest values sent when it returns.
  async request() {
    if (this.busy) { this.again = true; return; }
    this.busy = true;
    try {
      do {
        this.again = false;
        await this.draw(this.body());
      } while (this.again);
    } finally {
      this.busy = false;
    }
  }

  // The curve of body, or the problem that refuses it (the plot then marked stale).
  async draw(body) {
    clearErrors($("predict"));
    try {
      const p = await api("v1/predict", { method: "POST", body });
      this.magnitude.set({ lines: [{ x: p.frequency_hz, y: p.magnitude_db, color: COLORS[0], label: "|H|" }] });
      this.phase.set({ lines: [{ x: p.frequency_hz, y: p.phase_deg, color: COLORS[0], label: "phase" }] });
      figureTable($("predict-derived"), p.derived, DERIVED_UNITS);
      $("predict").dataset.drawn = JSON.stringify(body.parameters);
      $("predict").classList.remove("stale");
    } catch (error) {
      $("predict").classList.add("stale");
      if (!(error instanceof ApiError)) {
        $("predict-error").textContent = `The service could not be reached: ${error.message}`;
        return;
      }
      const rename = (field) => field.replace(/^parameters\./, "s-").replace(/^(mass|stiffness)$/, "p-$1");
      const problem = { ...error.problem, title: `${error.problem.title} (the curve shown is the last one drawn)` };
      showProblem(problem, { general: "predict-error", rename });
    }
  }
}
