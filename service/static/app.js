// The page at /: identify from a file, predict with sliders, reopen stored fits.
// Everything goes through the public API under v1/ (relative to <base>, so the page
// works under a proxy's path prefix); an API key is kept for this tab only.

import { $, ApiError, api, call, clearErrors, problemText, save, showProblem } from "./api.js";
import { LoadCases } from "./cases.js";
import { Predictor } from "./predict.js";
import { LinkedRange, Plot, formatNumber } from "./plot.js";
import {
  COLORS, DATA_COLOR, DB, DERIVED_UNITS, DIMENSIONAL_UNITS, NAMES, cell,
  estimateTable, figureTable, items, logGrid,
} from "./view.js";

const Z95 = 1.959963984540054;
const STAGES = {
  search: "searching for every minimum",
  intervals: "computing the 95 % intervals",
  diagnosis: "checking for common mistakes",
};
// --- tabs --------------------------------------------------------------------------------

function showView(name) {
  for (const tab of document.querySelectorAll(".tab")) {
    const selected = tab.getAttribute("aria-controls") === name;
    tab.setAttribute("aria-selected", String(selected));
    tab.tabIndex = selected ? 0 : -1;
    $(tab.getAttribute("aria-controls")).hidden = !selected;
  }
  if (name === "history") loadHistory();
  if (name === "predict") predictor.request();
}

// --- identify ------------------------------------------------------------------------------

const fitRange = new LinkedRange();
const fitPlots = {
  magnitude: new Plot($("fit-magnitude"), { ylabel: "|H| [dB]", unit: " dB" }),
  phase: new Plot($("fit-phase"), { ylabel: "phase [deg]", unit: "°" }),
  residuals: new Plot($("fit-residuals"), { ylabel: "residual [dB]", unit: " dB" }),
  phaseResiduals: new Plot($("fit-phase-residuals"), { ylabel: "residual [deg]", unit: "°" }),
};
Object.values(fitPlots).forEach((plot) => fitRange.add(plot));
let dropped = null;
let shown = null;

function identifyForm() {
  const file = dropped || $("file").files[0];
  const form = new FormData();
  if (file) form.append("file", file, file.name);
  form.append("mass", $("mass").value);
  form.append("stiffness", $("stiffness").value);
  for (const item of items($("fixed").value)) form.append("fixed", item);
  for (const item of items($("bounds").value)) form.append("bounds", item);
  for (const item of items($("labels").value)) form.append("labels", item);
  form.append("options", JSON.stringify({ intervals: $("intervals").value }));
  return { file, form };
}

async function identify(event) {
  event.preventDefault();
  const root = $("identify-form");
  clearErrors(root);
  const { file, form } = identifyForm();
  if (!file) {
    $("file-error").textContent = "Choose a measurement file (or drop one here).";
    $("file").focus();
    return;
  }
  $("run").disabled = true;
  $("result").hidden = true;
  shown = null;
  try {
    setProgress("uploading");
    const fit = await api("v1/fits", { method: "POST", body: form });
    await follow(fit.id);
    await openFit(fit.id);
  } catch (error) {
    if (error instanceof ApiError) showProblem(error.problem, { general: "form-error", file: "file-error" });
    else $("form-error").textContent = `The service could not be reached: ${error.message}`;
    setProgress("");
  } finally {
    $("run").disabled = false;
  }
}

function setProgress(text) {
  $("progress").textContent = text;
}

function describe(event) {
  if (event.status === "queued") return "queued";
  if (event.status !== "running") return event.status;
  const progress = event.progress || {};
  let text = STAGES[progress.stage] || "running";
  const done = [];
  if (progress.starts_done) done.push(`${progress.starts_done} starts done`);
  if (progress.intervals_total) {
    done.push(`${progress.intervals_done ?? 0} of ${progress.intervals_total} intervals`);
  }
  return done.length ? `${text} (${done.join(", ")})` : text;
}

// Follow a fit's event stream (read with fetch, so that it carries the key) to its end.
async function follow(id) {
  const response = await call(`v1/fits/${id}/events`, { accept: "text/event-stream" });
  const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += value;
    let end;
    while ((end = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      const data = block.split("\n").filter((l) => l.startsWith("data:")).map((l) => l.slice(5)).join("\n");
      if (data) setProgress(describe(JSON.parse(data)));
    }
  }
}

// The form's fields as a stored fit's request had them.
function fillForm(fit) {
  const request = fit.request;
  $("mass").value = request.mass;
  $("stiffness").value = request.stiffness;
  $("fixed").value = Object.entries(request.fixed || {}).map(([n, v]) => `${n}=${v}`).join(", ");
  $("bounds").value = Object.entries(request.bounds || {}).map(([n, [a, b]]) => `${n}=${a}:${b}`).join(", ");
  $("labels").value = Object.entries(fit.labels).map(([k, v]) => `${k}=${v}`).join(", ");
  if (fit.options?.intervals) $("intervals").value = fit.options.intervals;
}

let opening = 0;

// Show stored fit id; a later call wins over one still waiting for its answers.
async function openFit(id) {
  const token = ++opening;
  const current = () => token === opening;
  const fit = await api(`v1/fits/${id}`);
  if (!current()) return;
  const root = $("identify-form");
  clearErrors(root);
  if (fit.kind === "identify") fillForm(fit);
  if (fit.status === "failed") {
    $("result").hidden = true;
    showProblem(fit.error || { detail: "the fit failed" }, { general: "form-error", file: "file-error" });
    setProgress("failed");
    return;
  }
  if (fit.status !== "succeeded") {
    setProgress(fit.status);
    return;
  }
  if (fit.kind !== "identify") {
    $("form-error").textContent = "This is a load-case fit: download its JSON from the history.";
    return;
  }
  let measurement = null;
  if (fit.measurement_id) {
    try {
      measurement = await api(`v1/measurements/${fit.measurement_id}`);
    } catch (error) {
      if (!(error instanceof ApiError)) throw error;
    }
  }
  const solutions = solutionsOf(fit.result);
  const frequencies = measurement ? measurement.arrays.frequency_hz : fit.result.residuals.frequency_hz;
  const predicted = await curves(fit, solutions, logGrid(frequencies));
  if (!current()) return;
  setProgress(`done in ${formatNumber(fit.elapsed_s, 2)} s`);
  showResult(fit, measurement, solutions, predicted);
}

function solutionsOf(result) {
  const all = [{ name: "1 reported", parameters: result.parameters, statistics: result.statistics,
    warnings: [] }];
  result.alternatives.forEach((a, i) => {
    const kind = a.reason.startsWith("twin") ? "twin" : "local minimum";
    all.push({ name: `${i + 2} ${kind}`, parameters: a.parameters, statistics: a.statistics,
      reason: a.reason, warnings: a.warnings });
  });
  return all;
}

function valuesOf(parameters) {
  return Object.fromEntries(NAMES.map((n) => [n, parameters[n].value]));
}

function stiffnessOf(fit, parameters) {
  return parameters.stiffness ? parameters.stiffness.value : fit.request.stiffness;
}

function uncertaintyOf(result) {
  const names = result.correlation.names;
  const keep = names.map((n, i) => [n, i]).filter(([n]) => NAMES.includes(n));
  if (!keep.length) return null;
  const stderr = {};
  for (const [n] of keep) {
    const se = result.parameters[n].stderr;
    if (se === null || !Number.isFinite(se)) return null;
    stderr[n] = se;
  }
  const matrix = keep.map(([, i]) => keep.map(([, j]) => result.correlation.matrix[i][j]));
  return { stderr, correlation: { names: keep.map(([n]) => n), matrix } };
}

async function curves(fit, solutions, frequencies) {
  const uncertainty = uncertaintyOf(fit.result);
  return Promise.all(solutions.map(async (solution, i) => {
    const body = { parameters: valuesOf(solution.parameters), mass: fit.request.mass,
      stiffness: stiffnessOf(fit, solution.parameters), frequency_hz: frequencies };
    if (i === 0 && uncertainty) {
      try {
        return await api("v1/predict", { method: "POST", body: { ...body, parameters_uncertainty: uncertainty } });
      } catch (error) {
        if (!(error instanceof ApiError)) throw error;
      }
    }
    return api("v1/predict", { method: "POST", body });
  }));
}

function dataLayers(measurement) {
  if (!measurement) return { magnitude: [], phase: [] };
  const a = measurement.arrays;
  const db = a.magnitude.map((m) => DB * Math.log(m));
  const points = { x: a.frequency_hz, y: db, color: DATA_COLOR, label: "measured" };
  if (a.sigma_log_magnitude) {
    points.lo = db.map((y, i) => y - Z95 * DB * a.sigma_log_magnitude[i]);
    points.hi = db.map((y, i) => y + Z95 * DB * a.sigma_log_magnitude[i]);
  }
  const phase = a.phase_deg ? [{ x: a.frequency_hz, y: a.phase_deg, color: DATA_COLOR, label: "measured" }] : [];
  return { magnitude: [points], phase };
}

// Everything at once, from answers already in hand (so that nothing of another fit mixes in).
function showResult(fit, measurement, solutions, predicted) {
  const result = fit.result;
  shown = { fit, measurement };
  $("result").hidden = false;
  $("result-title").textContent = `Result of fit ${fit.id}`;
  $("message").textContent = result.message;
  showWarnings(result);
  showDiagnosis(result.diagnosis);
  const data = dataLayers(measurement);
  const lines = (key) => predicted.map((p, i) => ({ x: p.frequency_hz, y: p[key], color: COLORS[i % COLORS.length],
    label: `solution ${solutions[i].name}`, dash: i ? "6 3" : "" }));
  const band = (lo, hi) => (predicted[0][lo] ? [{ x: predicted[0].frequency_hz, lo: predicted[0][lo],
    hi: predicted[0][hi], color: COLORS[0], label: "95 % band" }] : []);
  const quiet = { render: false }; // all four get their layers, then render once
  fitPlots.magnitude.set({ points: data.magnitude, lines: lines("magnitude_db"),
    bands: band("magnitude_db_low", "magnitude_db_high") }, quiet);
  const phaseData = measurement?.has_phase !== false;
  fitPlots.phase.element.hidden = !phaseData;
  fitPlots.phase.set({ points: data.phase, lines: phaseData ? lines("phase_deg") : [],
    bands: phaseData ? band("phase_deg_low", "phase_deg_high") : [] }, quiet);
  const r = result.residuals;
  fitPlots.residuals.set({ lines: [{ x: r.frequency_hz, y: r.log_magnitude.map((v) => DB * v),
    color: COLORS[0], label: "magnitude residual" }] }, quiet);
  fitPlots.phaseResiduals.element.hidden = !r.phase_rad;
  fitPlots.phaseResiduals.set({ lines: r.phase_rad ? [{ x: r.frequency_hz,
    y: r.phase_rad.map((v) => (v * 180) / Math.PI), color: COLORS[0], label: "phase residual" }] : [] }, quiet);
  fitRange.set(null);
  showLegend(solutions, Boolean(predicted[0].magnitude_db_low), data, Boolean(result.parameters.stiffness));
  showSolutions(solutions);
  figureTable($("derived"), result.derived, DERIVED_UNITS);
  figureTable($("dimensional"), result.dimensional, DIMENSIONAL_UNITS);
}

const IMPORTANT = [/converge/i, /budget/i, /not identifiable|cannot be identified/i, /twin|equally well/i];

function ranked(warnings) {
  const rank = (w) => { const i = IMPORTANT.findIndex((re) => re.test(w)); return i < 0 ? IMPORTANT.length : i; };
  return warnings.map((w, i) => [rank(w), i, w]).sort((a, b) => a[0] - b[0] || a[1] - b[1]).map((x) => x[2]);
}

function showWarnings(result) {
  const list = $("warnings");
  list.replaceChildren();
  const all = [...result.warnings];
  result.alternatives.forEach((a, i) => a.warnings.forEach((w) => all.push(`Solution ${i + 2}: ${w}`)));
  for (const warning of ranked(all)) {
    const item = document.createElement("li");
    item.textContent = warning;
    list.appendChild(item);
  }
  for (const note of result.notes || []) {
    const item = document.createElement("li");
    item.className = "note";
    item.textContent = note;
    list.appendChild(item);
  }
}

function showDiagnosis(diagnosis) {
  const box = $("diagnosis");
  box.hidden = !diagnosis;
  if (!diagnosis) return;
  box.replaceChildren();
  const head = document.createElement("strong");
  head.textContent = `Likely mistake: ${diagnosis.likely_cause}`;
  const fix = document.createElement("p");
  fix.textContent = `Fix: ${diagnosis.fix}`;
  const stats = document.createElement("p");
  stats.textContent = `RMS residual ${formatNumber(diagnosis.as_given.rmse_db, 3)} dB as given, `
    + `${formatNumber(diagnosis.statistics.rmse_db, 3)} dB with the mistake undone.`;
  box.append(head, fix, stats);
}

function showLegend(solutions, hasBand, data, stiffnessEstimated) {
  const legend = $("fit-legend");
  legend.replaceChildren();
  const entry = (color, text, dash = "") => {
    const span = document.createElement("span");
    span.className = "key";
    span.innerHTML = `<svg width="24" height="10" aria-hidden="true"><line x1="0" x2="24" y1="5" y2="5" stroke="${color}" stroke-width="2" stroke-dasharray="${dash}"/></svg>`;
    span.append(text);
    legend.append(span);
  };
  if (data.magnitude.length) entry(DATA_COLOR, data.magnitude[0].lo ? "measured (bars: 95 % from sigma)" : "measured", "2 2");
  solutions.forEach((s, i) => entry(COLORS[i % COLORS.length], `solution ${s.name}`, i ? "6 3" : ""));
  const exact = stiffnessEstimated ? "; k taken as exact" : "";
  if (hasBand) entry(COLORS[0], `95 % band of solution 1 (Wald${exact})`, "1 1");
}

function showSolutions(solutions) {
  const box = $("solutions");
  box.replaceChildren();
  for (const solution of solutions) {
    const fitness = solution.statistics.rmse_db !== undefined
      ? `RMS residual ${formatNumber(solution.statistics.rmse_db, 3)} dB`
      : `chi-square ${formatNumber(solution.statistics.delta_chi2, 3)} above the best`;
    const reason = solution.reason ? `: ${solution.reason}` : "";
    box.appendChild(estimateTable(`Solution ${solution.name}${reason} (${fitness})`, solution.parameters));
  }
}

const DOWNLOADS = {
  json: { accept: "application/json", ext: "json" },
  csv: { accept: "text/csv", ext: "csv" },
  png: { accept: "image/png", ext: "png" },
  svg: { accept: "image/svg+xml", ext: "svg" },
  uff: { accept: "application/x-uff", ext: "uff" },
};

async function download(kind, fit = shown?.fit) {
  if (!fit) return;
  const { accept, ext } = DOWNLOADS[kind];
  try {
    await save(await call(`v1/fits/${fit.id}`, { accept }), `fit-${fit.id}.${ext}`);
  } catch (error) {
    $("form-error").textContent = error instanceof ApiError ? problemText(error.problem) : error.message;
  }
}

function takeDrop(event) {
  event.preventDefault();
  $("drop").classList.remove("over");
  const [file] = event.dataTransfer.files;
  if (!file) return;
  dropped = file;
  $("file-error").textContent = "";
  $("drop").querySelector(".hint").textContent = `dropped: ${file.name}`;
}

// --- predict -----------------------------------------------------------------------------

const predictor = new Predictor();

function openInPredict() {
  if (!shown) return;
  const { fit } = shown;
  predictor.setValues(valuesOf(fit.result.parameters));
  $("p-mass").value = fit.request.mass;
  $("p-stiffness").value = stiffnessOf(fit, fit.result.parameters);
  showView("predict");
}

// --- history -------------------------------------------------------------------------------

async function loadHistory() {
  const body = $("history-table").tBodies[0];
  $("history-error").textContent = "";
  try {
    const page = await api("v1/fits?limit=25");
    body.replaceChildren();
    for (const fit of page.items) {
      const row = body.insertRow();
      row.dataset.id = fit.id;
      cell(row, new Date(fit.created_at).toLocaleString());
      cell(row, fit.status);
      cell(row, fit.kind === "identify" ? "identify" : "load cases");
      cell(row, Object.entries(fit.labels).map(([k, v]) => `${k}=${v}`).join(", "));
      const action = row.insertCell();
      const button = document.createElement("button");
      button.type = "button";
      button.textContent = fit.kind === "identify" ? "Open" : "JSON";
      button.setAttribute("aria-label", `${button.textContent} fit ${fit.id}`);
      button.disabled = fit.kind === "identify" && fit.status !== "succeeded" && fit.status !== "failed";
      button.addEventListener("click", () => reopen(fit));
      action.appendChild(button);
    }
    if (!page.items.length) cell(body.insertRow(), "No fits kept yet.").colSpan = 5;
  } catch (error) {
    $("history-error").textContent = error instanceof ApiError ? problemText(error.problem) : error.message;
  }
}

async function reopen(fit) {
  if (fit.kind !== "identify") {
    await download("json", fit);
    return;
  }
  showView("identify");
  if (mode() !== "single") $("identify-form").querySelector("input[name=mode][value=single]").click();
  setProgress("opening");
  try {
    await openFit(fit.id);
  } catch (error) {
    $("form-error").textContent = error instanceof ApiError ? problemText(error.problem) : error.message;
  }
}

// --- wiring --------------------------------------------------------------------------------

const tabs = [...document.querySelectorAll(".tab")];
for (const tab of tabs) {
  tab.addEventListener("click", () => showView(tab.getAttribute("aria-controls")));
  tab.addEventListener("keydown", (event) => { // the arrow keys move between the tabs
    const step = { ArrowRight: 1, ArrowLeft: -1 }[event.key];
    if (!step) return;
    const next = tabs[(tabs.indexOf(tab) + step + tabs.length) % tabs.length];
    next.focus();
    showView(next.getAttribute("aria-controls"));
  });
}
const loadCases = new LoadCases({ progress: setProgress, intervals: $("intervals") });

function mode() {
  return document.querySelector("input[name=mode]:checked").value;
}

for (const radio of document.querySelectorAll("input[name=mode]")) {
  radio.addEventListener("change", () => {
    const cases = mode() === "cases";
    $("single-block").hidden = cases;
    $("cases-block").hidden = !cases;
    $("result").hidden = cases || !shown;
    $("cases-result").hidden = !cases || !loadCases.shown;
  });
}
$("identify-form").addEventListener("submit", async (event) => {
  if (mode() === "single") {
    await identify(event);
    return;
  }
  event.preventDefault();
  $("run").disabled = true;
  try {
    await loadCases.run();
  } finally {
    $("run").disabled = false;
  }
});
$("file").addEventListener("change", () => { dropped = null; $("drop").querySelector(".hint").textContent = "or drop a file here"; });
$("drop").addEventListener("dragover", (event) => { event.preventDefault(); $("drop").classList.add("over"); });
$("drop").addEventListener("dragleave", () => $("drop").classList.remove("over"));
$("drop").addEventListener("drop", takeDrop);
// A file dropped anywhere else must not make the browser leave the page to show it.
for (const kind of ["dragover", "drop"]) {
  window.addEventListener(kind, (event) => {
    if (!(event.target instanceof HTMLInputElement && event.target.type === "file")) event.preventDefault();
  });
}
$("reset-zoom").addEventListener("click", () => fitRange.set(null));
$("refresh-history").addEventListener("click", loadHistory);
$("to-predict").addEventListener("click", openInPredict);
for (const button of document.querySelectorAll("[data-download]")) {
  button.addEventListener("click", () => download(button.dataset.download));
}
document.body.dataset.ready = "true";
loadHistory(); // learns at once whether the service wants a key (a 401 asks for it)
