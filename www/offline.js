// Registers ../sw.js (the page's service worker: offline after one load, and COOP/COEP
// on a plain static host so the threaded build runs). A plain host's page is isolated
// only once the worker controls it: reload then, at most once, never in a loop. A
// classic script of its own (not inline), so the Content-Security-Policy needs no
// 'unsafe-inline'.
(() => {
  const sw = navigator.serviceWorker;
  if (!sw || !window.isSecureContext) return;
  const FLAG = 'quarry-sw-reloaded';
  const reloadForIsolation = () => {
    if (window.crossOriginIsolated !== false || sessionStorage.getItem(FLAG)) return;
    sessionStorage.setItem(FLAG, '1');
    window.location.reload();
  };
  sw.addEventListener('controllerchange', reloadForIsolation);
  sw.register(new URL('sw.js', document.baseURI)).then(
    (registration) => {
      if (registration.active && !sw.controller) reloadForIsolation();
      sw.ready.then(() => {
        document.documentElement.dataset.offline = 'ready';
      });
    },
    (e) => console.warn('quarry: no service worker (no offline use, no threads on a plain host)', e),
  );
})();
