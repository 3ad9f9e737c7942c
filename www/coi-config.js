// coi-serviceworker's settings (read by ./coi-serviceworker.js, loaded next): it makes a
// plain static host cross-origin isolated (threads); reload at most once, never in a
// loop. A file of its own, not inline, so the Content-Security-Policy needs no
// 'unsafe-inline'.
window.coi = {
  doReload: () => {
    if (!sessionStorage.getItem('quarry-coi-reloaded')) {
      sessionStorage.setItem('quarry-coi-reloaded', '1');
      window.location.reload();
    }
  },
  quiet: true,
};
