// The static site's service worker (`adversar site` fills in SITE): the site offline after the first
// visit, and cross-origin isolation on hosts that cannot send headers.
//
// - Offline: installing fetches the page, its modules, the listings, the maps and the policies'
//   manifests into a cache named by the site's version; every other file of the site (the wasm
//   builds, the weights) is cached the first time it is fetched. A request is answered from the
//   cache, else from the network. A new site has a new version, so a new worker, which drops the
//   old caches when it takes over.
// - Isolation: every response it gives carries COOP/COEP, as `adversar serve` sends them, so the
//   page may share memory with its workers (the threaded build) on a host such as GitHub Pages.
//   The npm package coi-serviceworker does that alone; a scope has one service worker, so this one
//   does both.
//
// `adversar serve` sends this file unfilled, and the page it serves registers no service worker.

const SITE = null;

const PREFIX = 'adversar-';
const CACHE = SITE ? `${PREFIX}${SITE.version}` : null;

self.addEventListener('install', (event) => {
  if (!SITE) return;
  event.waitUntil(caches.open(CACHE).then((cache) => cache.addAll(SITE.precache)).then(() => self.skipWaiting()));
});

self.addEventListener('activate', (event) => {
  event.waitUntil((async () => {
    for (const name of await caches.keys()) {
      if (name.startsWith(PREFIX) && name !== CACHE) await caches.delete(name);
    }
    await self.clients.claim();
  })());
});

/** `response` with the isolation headers added (an opaque or failed one as it is). */
function isolated(response) {
  if (!response || response.status === 0 || response.type === 'opaque') return response;
  const headers = new Headers(response.headers);
  headers.set('Cross-Origin-Opener-Policy', 'same-origin');
  headers.set('Cross-Origin-Embedder-Policy', 'require-corp');
  return new Response(response.body, { status: response.status, statusText: response.statusText, headers });
}

/** The cached copy of `request`, else the network's (cached when it is a whole success). */
async function answer(request) {
  const cache = await caches.open(CACHE);
  // The page, opened at the site's folder or as index.html, under `?embed` or any other query.
  const navigate = request.mode === 'navigate';
  const url = new URL(request.url);
  const key = navigate && url.pathname.endsWith('/') ? new URL('index.html', url).href : request;
  const cached = await cache.match(key, { ignoreSearch: navigate });
  if (cached) return cached;
  const response = await fetch(request);
  if (response.ok && response.status === 200) await cache.put(request, response.clone());
  return response;
}

self.addEventListener('fetch', (event) => {
  const { request } = event;
  if (!SITE || request.method !== 'GET' || new URL(request.url).origin !== self.location.origin) return;
  event.respondWith(answer(request).then(isolated));
});

// The page asks for the files its worker will load (the build it trains and evaluates with), so
// that they are here when the network is not.
self.addEventListener('message', (event) => {
  const { warm } = event.data ?? {};
  if (!SITE || !Array.isArray(warm)) return;
  // Only files of this site: a build this machine could not make is not asked for.
  const base = new URL('./', self.location.href).href;
  const here = warm.filter((url) => SITE.lazy.includes(url.slice(base.length)) && url.startsWith(base));
  event.waitUntil(caches.open(CACHE).then(async (cache) => {
    for (const url of here) {
      if (!(await cache.match(url))) await cache.add(url).catch(() => {});
    }
  }));
});
