// The public API under v1/ (relative to the page's <base>), with the key kept for this
// tab; problems shown next to the field they name.

export const KEY = "airspring-id.api-key";
export const $ = (id) => document.getElementById(id);

export class ApiError extends Error {
  constructor(problem) {
    super(problem.detail || problem.title || "request failed");
    this.problem = problem;
  }
}

let keyPrompt = null;

// Ask for the key (once for all waiting calls). Resolves when one is given; rejects
// with an ApiError when the dialog is closed without one (Escape).
function askKey(refused) {
  if (!keyPrompt) {
    keyPrompt = new Promise((resolve, reject) => {
      const dialog = $("key-dialog");
      $("key-error").textContent = refused ? "That key was refused; give another." : "";
      $("key-input").value = "";
      let given = false;
      $("key-form").onsubmit = () => {
        given = true;
        sessionStorage.setItem(KEY, $("key-input").value.trim());
      };
      dialog.addEventListener("close", () => {
        keyPrompt = null;
        if (given) resolve();
        else reject(new ApiError({ title: "API key needed", detail: "this service needs an API key: "
          + "give it when the page asks (try the action again)" }));
      }, { once: true });
      dialog.showModal();
      $("key-input").focus();
    });
  }
  return keyPrompt;
}

function headers(accept) {
  const found = new Headers({ Accept: accept });
  const key = sessionStorage.getItem(KEY);
  if (key) found.set("Authorization", `Bearer ${key}`);
  return found;
}

async function problemOf(response) {
  try {
    return await response.json();
  } catch {
    return { title: response.statusText, status: response.status, detail: `HTTP ${response.status}` };
  }
}

// fetch a v1 path; a 401 asks for the key and tries again. Returns the Response.
export async function call(path, { method = "GET", body, accept = "application/json" } = {}) {
  for (;;) {
    const h = headers(accept);
    let payload = body;
    if (body !== undefined && !(body instanceof FormData)) {
      h.set("Content-Type", "application/json");
      payload = JSON.stringify(body);
    }
    const response = await fetch(path, { method, headers: h, body: payload });
    if (response.status === 401) {
      await askKey(Boolean(sessionStorage.getItem(KEY)));
      continue;
    }
    if (!response.ok) throw new ApiError(await problemOf(response));
    return response;
  }
}

export async function api(path, options) {
  return (await call(path, options)).json();
}

// --- problems shown next to the field they name ----------------------------------------

export function clearErrors(root) {
  for (const element of root.querySelectorAll(".error")) element.textContent = "";
  for (const element of root.querySelectorAll("[aria-invalid]")) element.removeAttribute("aria-invalid");
}

// Title and detail of a problem, with its row and column when the detail does not
// already name them.
export function problemText(problem) {
  const detail = problem.detail || "";
  const where = [];
  if (problem.row != null && !detail.includes(`row ${problem.row}`)) where.push(`row ${problem.row}`);
  if (problem.column != null && !detail.includes(String(problem.column))) where.push(`column ${problem.column}`);
  const head = problem.title ? `${problem.title}: ` : "";
  return `${head}${where.length ? `${where.join(", ")}: ` : ""}${detail}`;
}

// Show a problem by the field it names: the element "<id>-error" of the input "<id>",
// where id is rename(the field) (by default its first part); a problem of a measurement's
// rows goes to the element file, the rest to general.
export function showProblem(problem, { general, file = null, rename = (f) => f.split(/[.[]/)[0] }) {
  const items = problem.errors && problem.errors.length
    ? problem.errors.map((e) => ({ ...problem, field: e.field, detail: e.message }))
    : [problem];
  for (const item of items) {
    const name = item.field ? rename(item.field) : "";
    let target = name ? $(`${name}-error`) : null;
    if (!target && file && (item.row != null || item.type?.includes("measurement"))) target = $(file);
    if (!target) target = $(general);
    target.textContent = problemText(item);
    const input = name ? $(name) : null;
    if (input) input.setAttribute("aria-invalid", "true");
  }
}

// Save a response body as a file named name.
export async function save(response, name) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(await response.blob());
  link.download = name;
  document.body.appendChild(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 10000);
}
