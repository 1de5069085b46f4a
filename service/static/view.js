// What the views share: colours, units, tables of figures and of estimates.

import { formatNumber } from "./plot.js";

export const NAMES = ["alpha", "beta1", "beta2", "xi1", "xi2"];
export const COLORS = ["#1f5fa8", "#c0392b", "#2e8b57", "#8e44ad", "#d35400"];
export const DATA_COLOR = "#555";
export const DB = 20 / Math.LN10;
export const CURVE_POINTS = 400;

// Comma-separated items of a text field.
export function items(text) {
  return text.split(",").map((s) => s.trim()).filter(Boolean);
}

// CURVE_POINTS log-spaced frequencies over the range of frequencies.
export function logGrid(frequencies) {
  const lo = Math.min(...frequencies.filter((f) => f > 0));
  const hi = Math.max(...frequencies);
  return Array.from({ length: CURVE_POINTS }, (_, i) => lo * (hi / lo) ** (i / (CURVE_POINTS - 1)));
}

export function cell(row, text, header = false) {
  const element = document.createElement(header ? "th" : "td");
  if (header) element.scope = "row";
  element.textContent = text;
  row.appendChild(element);
  return element;
}

export const DERIVED_UNITS = { equivalent_stiffness: "N/m", natural_frequency_hz: "Hz", resonance_frequency_hz: "Hz",
  peak_transmissibility: "-", isolation_frequency_hz: "Hz" };
export const DIMENSIONAL_UNITS = { k: "N/m", k_aux: "N/m", k1: "N/m", k2: "N/m", c1: "N s/m", c2: "N s/m" };

export function figureTable(table, figures, units) {
  table.replaceChildren();
  const body = table.createTBody();
  for (const [name, value] of Object.entries(figures || {})) {
    const row = body.insertRow();
    row.dataset.name = name;
    cell(row, name.replaceAll("_", " "), true);
    cell(row, formatNumber(value, 5)).dataset.value = String(value);
    cell(row, units[name] || "");
  }
}

// A table of estimates (value, stderr, 95 % interval, identifiable), one row a name.
export function estimateTable(caption, estimates, nameTitle = "parameter") {
  const table = document.createElement("table");
  table.className = "parameters";
  table.createCaption().textContent = caption;
  const head = table.createTHead().insertRow();
  for (const title of [nameTitle, "value", "stderr", "95 % interval", "identifiable"]) {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = title;
    head.appendChild(th);
  }
  const body = table.createTBody();
  for (const [name, p] of Object.entries(estimates)) {
    const row = body.insertRow();
    row.dataset.name = name;
    cell(row, name, true);
    cell(row, formatNumber(p.value, 5)).dataset.value = String(p.value);
    cell(row, p.fixed ? "fixed" : formatNumber(p.stderr, 3));
    const known = p.ci95 && p.ci95.some((end) => end !== null);
    cell(row, known ? `[${formatNumber(p.ci95[0], 4)}, ${formatNumber(p.ci95[1], 4)}]` : p.fixed ? "fixed" : "–");
    cell(row, p.fixed ? "fixed" : p.identifiable ? "yes" : "no");
  }
  return table;
}
