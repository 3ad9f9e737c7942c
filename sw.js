// Quarry's service worker (it sits beside index.html: a service worker controls only
// the pages at or below its own folder). Two jobs, one worker (a page has one):
// - offline: the app's files are cached when it installs, and every file the app
//   fetches is kept as it comes; the network comes first, the cache when it fails, so
//   the page works offline after one load and is never stale online;
// - threads on a plain static host: every response gets COOP/COEP, which makes the page
//   cross-origin isolated (SharedArrayBuffer) where the host cannot send the headers
//   (the job coi-serviceworker does; www/offline.js reloads once to take it up).
// Only same-origin GETs are handled: the page fetches nothing from anywhere else.

const CACHE = 'quarry-app-v1';
const APP = [
  './',
  'www/app.js',
  'www/format.js',
  'www/settings.js',
  'www/worker.js',
  'www/style.css',
  'www/offline.js',
  'www/pkg/quarry_web.js',
  'www/pkg/quarry_web_bg.wasm',
  'www/pkg-mt/quarry_web.js',
  'www/pkg-mt/quarry_web_bg.wasm',
];

self.addEventListener('install', (event) => {
  event.waitUntil(
    (async () => {
      const cache = await caches.open(CACHE);
      // One by one: a file missing (a build without threads) must not fail the rest.
      await Promise.all(APP.map((f) => cache.add(new URL(f, self.registration.scope)).catch(() => {})));
      await self.skipWaiting();
    })(),
  );
});

self.addEventListener('activate', (event) => event.waitUntil(self.clients.claim()));

function isolated(response) {
  if (response.status === 0 || response.type === 'opaque') return response;
  const headers = new Headers(response.headers);
  headers.set('Cross-Origin-Embedder-Policy', 'require-corp');
  headers.set('Cross-Origin-Opener-Policy', 'same-origin');
  headers.set('Cross-Origin-Resource-Policy', 'same-origin');
  return new Response(response.body, { status: response.status, statusText: response.statusText, headers });
}

self.addEventListener('fetch', (event) => {
  const request = event.request;
  const url = new URL(request.url);
  if (request.method !== 'GET' || url.origin !== self.location.origin) return;
  if (request.cache === 'only-if-cached' && request.mode !== 'same-origin') return;
  // The page under any query (?demo=pit&offset=...) is one entry: the scope's own.
  const key = request.mode === 'navigate' ? new Request(self.registration.scope) : request;
  event.respondWith(
    (async () => {
      const cache = await caches.open(CACHE);
      try {
        const response = await fetch(request);
        if (response.ok) await cache.put(key, response.clone());
        return isolated(response);
      } catch (e) {
        const hit = await cache.match(key);
        if (hit) return isolated(hit);
        throw e;
      }
    })(),
  );
});
