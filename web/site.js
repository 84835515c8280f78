// The page as a static site (`adversar site`): its service worker (offline use, and cross-origin
// isolation where the host sends no headers), the embed, and the policy trained here, kept across
// reloads in IndexedDB.

/** Whether the page shows only the board, Play, Reset and speed (`?embed`, for an `<iframe>`). */
export const embedded = new URLSearchParams(location.search).has('embed');

/** Set for one reload: the page reloaded itself once to come under its service worker. */
const RELOADED = 'adversar-isolation-reload';

/** Waits up to `ms` for a service worker to control the page; whether one does. */
function controlled(ms) {
  if (navigator.serviceWorker.controller) return Promise.resolve(true);
  return new Promise((resolve) => {
    const timer = setTimeout(() => resolve(false), ms);
    navigator.serviceWorker.addEventListener('controllerchange', () => { clearTimeout(timer); resolve(true); }, { once: true });
  });
}

/**
 * Registers the service worker of the site of version `siteVersion` (null where `adversar serve`
 * sent the page: it registers none); where the host sent no isolation headers, reloads once
 * under it so the page is isolated (its training may use threads). Resolves with a note for the
 * status line, or null; never resolves when it reloads.
 */
export async function startSite(siteVersion, onUpdate) {
  if (!siteVersion) return null;
  if (!('serviceWorker' in navigator)) return 'this browser offers no service worker: the site needs the network on every visit';
  const wasControlled = Boolean(navigator.serviceWorker.controller);
  try {
    await navigator.serviceWorker.register('sw.js');
  } catch (e) {
    return `the site's service worker did not register (${e.message}): the site needs the network on every visit`;
  }
  // A later version of the site took over: this page runs the old one until it is reloaded.
  if (wasControlled) navigator.serviceWorker.addEventListener('controllerchange', onUpdate);
  // Isolation cannot come to an embedded frame (its parent decides) nor after a reload that did not
  // bring it; a worker that takes longer than 5 s to install (a slow network) isolates the next visit.
  const canIsolate = !self.crossOriginIsolated && window.top === window && !sessionStorage.getItem(RELOADED);
  if (canIsolate && !wasControlled && (await controlled(5_000))) {
    sessionStorage.setItem(RELOADED, '1');
    location.reload();
    return new Promise(() => {});
  }
  sessionStorage.removeItem(RELOADED);
  return null;
}

/** Asks the service worker to keep `paths` (the builds the page and its worker load) for offline use. */
export function keepForOffline(paths) {
  const worker = navigator.serviceWorker?.controller;
  if (worker) worker.postMessage({ warm: paths.map((p) => new URL(p, location.href).href) });
}

/** The full page's address for the scene now in the address bar (the embed's link out). */
export function fullPageUrl() {
  const url = new URL(location.href);
  url.searchParams.delete('embed');
  return url.href;
}

const DB = 'adversar';
const STORE = 'trained';

/** The page's IndexedDB database, opened (and made on first use). */
function database() {
  return new Promise((resolve, reject) => {
    const request = indexedDB.open(DB, 1);
    request.onupgradeneeded = () => request.result.createObjectStore(STORE);
    request.onsuccess = () => resolve(request.result);
    request.onerror = () => reject(request.error);
  });
}

/** Runs `work(store)` in a transaction of `mode`; resolves with the request's result. */
async function inStore(mode, work) {
  const db = await database();
  return new Promise((resolve, reject) => {
    const request = work(db.transaction(STORE, mode).objectStore(STORE));
    request.onsuccess = () => resolve(request.result);
    request.onerror = () => reject(request.error);
  }).finally(() => db.close());
}

/** Keeps the policy trained here (`{ manifest, weights }`) for the next visit. */
export const saveTrained = (policy) => inStore('readwrite', (store) => store.put(policy, 'last'));

/** The policy trained here on an earlier visit, or null. */
export const loadTrained = () => inStore('readonly', (store) => store.get('last')).then((p) => p ?? null);
