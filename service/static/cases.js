// Load cases of one air spring: several files with mass and gauge pressure each,
// identified together into the air spring's six constants
// (POST v1/identify/load-cases/upload).

import { $, ApiError, api, call, clearErrors, problemText, save } from "./api.js";
import { LinkedRange, Plot, formatNumber } from "./plot.js";
import { COLORS, DB, cell, estimateTable, logGrid } from "./view.js";

const ROUTE = "v1/identify/load-cases/upload";
const DOWNLOADS = {
  csv: { accept: "text/csv", ext: "csv" },
  png: { accept: "image/png", ext: "png" },
  svg: { accept: "image/svg+xml", ext: "svg" },
};

export class LoadCases {
  // progress: shows a line of progress; intervals: the interval method's select.
  constructor({ progress, intervals }) {
    this.progress = progress;
    this.intervals = intervals;
    this.count = 0;
    this.shown = null;
    this.range = new LinkedRange();
    this.magnitude = new Plot($("cases-magnitude"), { ylabel: "|H| [dB]", unit: " dB" });
    this.phase = new Plot($("cases-phase"), { ylabel: "phase [deg]", unit: "°" });
    this.range.add(this.magnitude);
    this.range.add(this.phase);
    $("add-case").addEventListener("click", () => this.addRow().querySelector("input").focus());
    for (const button of document.querySelectorAll("[data-cases-download]")) {
      button.addEventListener("click", () => this.download(button.dataset.casesDownload));
    }
    $("cases-reset-zoom").addEventListener("click", () => this.range.set(null));
    this.addRow();
    this.addRow();
  }

  addRow() {
    const i = this.count;
    this.count += 1;
    const row = $("cases-rows").insertRow();
    row.dataset.case = String(i);
    const field = (name, html) => {
      const td = row.insertCell();
      td.innerHTML = html;
      return td.querySelector("input");
    };
    field("file", `<input id="case-${i}-file" type="file" aria-label="Case ${i + 1}: file">`);
    field("mass", `<input id="case-${i}-mass" type="number" step="any" min="0" aria-label="Case ${i + 1}: body mass [kg]">`);
    field("pressure", `<input id="case-${i}-gauge_pressure_pa" type="number" step="any" min="0" aria-label="Case ${i + 1}: gauge pressure [Pa]">`);
    field("label", `<input id="case-${i}-label" type="text" aria-label="Case ${i + 1}: label">`);
    const remove = row.insertCell().appendChild(document.createElement("button"));
    remove.type = "button";
    remove.textContent = "Remove";
    remove.setAttribute("aria-label", `Remove case ${i + 1}`);
    remove.addEventListener("click", () => row.remove());
    const error = document.createElement("p");
    error.className = "error";
    error.id = `case-${i}-error`;
    error.setAttribute("role", "alert");
    row.insertCell().appendChild(error);
    return row;
  }

  // The multipart form: one file part a case (renamed when two files share a name) and
  // the cases as a JSON array; null (with the problem shown) if a row is incomplete.
  form() {
    const form = new FormData();
    const cases = [];
    const names = new Set();
    for (const row of $("cases-rows").rows) {
      const i = row.dataset.case;
      const file = $(`case-${i}-file`).files[0];
      if (!file) {
        $(`case-${i}-error`).textContent = "Choose this case's measurement file.";
        return null;
      }
      const name = names.has(file.name) ? `case${i}-${file.name}` : file.name;
      names.add(name);
      form.append("file", file, name);
      cases.push({ file: name, mass: $(`case-${i}-mass`).value, gauge_pressure_pa: $(`case-${i}-gauge_pressure_pa`).value,
        label: $(`case-${i}-label`).value || `case ${Number(i) + 1}` });
    }
    form.append("cases", JSON.stringify(cases));
    form.append("options", JSON.stringify({ intervals: this.intervals.value }));
    this.sent = cases;
    return form;
  }

  async run() {
    clearErrors($("cases-block"));
    const form = this.form();
    if (!form) return;
    this.progress("identifying the load cases");
    try {
      const result = await api(ROUTE, { method: "POST", body: form });
      this.lastForm = form;
      await this.show(result);
      this.progress(`done in ${formatNumber(result.elapsed_s, 2)} s`);
    } catch (error) {
      this.progress("");
      if (!(error instanceof ApiError)) throw error;
      this.showProblem(error.problem);
    }
  }

  // A problem of the request or of one file, shown in the row it names.
  showProblem(problem) {
    const rows = [...$("cases-rows").rows];
    for (const item of problem.errors?.length ? problem.errors.map((e) => ({ ...problem, ...e, detail: e.message })) : [problem]) {
      const named = /^cases\.(\d+)\.(\w+)/.exec(item.field || "");
      let row = named ? rows[Number(named[1])] : null;
      if (!row && item.file) row = rows[this.sent.findIndex((c) => c.file === item.file)];
      const target = row ? $(`case-${row.dataset.case}-error`) : $("cases-error");
      target.textContent = problemText(named ? { ...item, title: named[2].replaceAll("_", " ") } : item);
      if (row && named) $(`case-${row.dataset.case}-${named[2]}`)?.setAttribute("aria-invalid", "true");
    }
  }

  async show(result) {
    this.shown = result;
    $("cases-result").hidden = false;
    $("cases-message").textContent = result.message;
    const warnings = $("cases-warnings");
    warnings.replaceChildren(...result.warnings.map((w) => Object.assign(document.createElement("li"), { textContent: w })));
    const constants = $("cases-constants");
    constants.replaceChildren(estimateTable("The air spring's constants", result.constants, "constant"));
    const area = result.effective_area_m2;
    $("cases-area").textContent = `Effective area A_ef = m g / p_g: ${formatNumber(area.value, 4)} m² `
      + `(from ${formatNumber(area.min, 4)} to ${formatNumber(area.max, 4)} over the cases)`;
    this.caseTable(result.cases);
    await this.plot(result.cases);
  }

  caseTable(cases) {
    const table = $("cases-table");
    table.tBodies[0]?.remove();
    const body = table.createTBody();
    for (const c of cases) {
      const row = body.insertRow();
      row.dataset.label = c.label;
      cell(row, c.label, true);
      cell(row, formatNumber(c.mass, 5));
      cell(row, formatNumber(c.gauge_pressure_pa, 5));
      const k = c.stiffness;
      cell(row, `${formatNumber(k.value, 5)} ± ${formatNumber(k.stderr, 2)}`).dataset.value = String(k.value);
      for (const name of ["alpha", "beta1", "beta2", "xi1", "xi2"]) {
        cell(row, formatNumber(c.parameters[name].value, 4)).dataset.value = String(c.parameters[name].value);
      }
    }
  }

  // Each case's model, and its data: the model at the fitted frequencies plus the
  // residuals (ln|H_meas| - ln|H_model|, and the phase's).
  async plot(cases) {
    const drawn = await Promise.all(cases.map(async (c) => {
      const suspension = { parameters: Object.fromEntries(Object.entries(c.parameters).map(([n, p]) => [n, p.value])),
        mass: c.mass, stiffness: c.stiffness.value };
      const r = c.residuals;
      const [curve, at] = await Promise.all([
        api("v1/predict", { method: "POST", body: { ...suspension, frequency_hz: logGrid(r.frequency_hz) } }),
        api("v1/predict", { method: "POST", body: { ...suspension, frequency_hz: r.frequency_hz } }),
      ]);
      return { c, curve, at };
    }));
    const color = (i) => COLORS[i % COLORS.length];
    $("cases-legend").replaceChildren(...drawn.map(({ c }, i) => {
      const key = document.createElement("span");
      key.className = "key";
      key.innerHTML = `<svg width="24" height="10" aria-hidden="true"><line x1="0" x2="24" y1="5" y2="5" stroke="${color(i)}" stroke-width="2"/></svg>`;
      key.append(c.label);
      return key;
    }));
    this.magnitude.set({
      lines: drawn.map(({ c, curve }, i) => ({ x: curve.frequency_hz, y: curve.magnitude_db, color: color(i), label: `${c.label} model` })),
      points: drawn.map(({ c, at }, i) => ({ x: at.frequency_hz, color: color(i), label: `${c.label} measured`,
        y: at.magnitude_db.map((v, j) => v + DB * c.residuals.log_magnitude[j]) })),
    }, { render: false });
    const withPhase = drawn.filter(({ c }) => c.residuals.phase_rad);
    this.phase.element.hidden = !withPhase.length;
    this.phase.set({
      lines: withPhase.map(({ c, curve }) => ({ x: curve.frequency_hz, y: curve.phase_deg, color: color(drawn.findIndex((d) => d.c === c)), label: `${c.label} model` })),
      points: withPhase.map(({ c, at }) => ({ x: at.frequency_hz, color: color(drawn.findIndex((d) => d.c === c)), label: `${c.label} measured`,
        y: at.phase_deg.map((v, j) => v + (c.residuals.phase_rad[j] * 180) / Math.PI) })),
    }, { render: false });
    this.range.set(null);
  }

  async download(kind) {
    if (!this.shown) return;
    try {
      if (kind === "json") {
        await save(new Response(JSON.stringify(this.shown, null, 2)), "load-cases.json");
        return;
      }
      const { accept, ext } = DOWNLOADS[kind];
      this.progress(`making the ${ext.toUpperCase()} (the fit is run again)`);
      await save(await call(ROUTE, { method: "POST", body: this.lastForm, accept }), `load-cases.${ext}`);
      this.progress("");
    } catch (error) {
      $("cases-error").textContent = error instanceof ApiError ? problemText(error.problem) : error.message;
    }
  }
}
