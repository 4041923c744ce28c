// Injected into a copy of report.html by check_report.sh: after every image has loaded (or
// failed), writes what a reader would see as wrong into <pre id="travsim-check"> as JSON.
window.addEventListener('load', () => {
  const viewport = document.documentElement.clientWidth;
  const images = [...document.images];
  const broken = images.filter(i => !i.complete || i.naturalWidth === 0).map(i => i.getAttribute('src'));
  const overflowing = [...document.querySelectorAll('table')]
    .filter(t => t.getBoundingClientRect().right > viewport + 0.5 || t.scrollWidth > t.clientWidth + 1)
    .map(t => t.rows.length ? t.rows[0].innerText.replace(/\s+/g, ' ').slice(0, 60) : '(empty table)');
  const verdicts = [...document.querySelectorAll('ul.verdicts li')].map(li => li.innerText);
  const out = document.createElement('pre');
  out.id = 'travsim-check';
  out.textContent = JSON.stringify({
    viewport, images: images.length, broken, overflowing,
    page_overflows: document.documentElement.scrollWidth > viewport, verdicts,
  });
  document.body.appendChild(out);
});
