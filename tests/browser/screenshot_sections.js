// Usage: node screenshot_sections.js page.html OUT_DIR [selector]
// One screenshot per <section> (or per element matching selector) of a page, for looking at it.
'use strict';
const path = require('path');
const {launch} = require('./browser');

(async () => {
  const [file, out_dir, selector] = process.argv.slice(2);
  const {browser, close} = await launch();
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1280, height: 1000});
    await page.goto('file://' + path.resolve(file), {waitUntil: 'load'});
    await page.evaluate(async () => { await Promise.all([...document.images].map(i => { i.loading = 'eager'; return i.decode().catch(() => null); })); });
    const els = await page.$$(selector || 'section');
    for (let i = 0; i < els.length; ++i) {
      const id = await els[i].evaluate(e => e.id || '');
      const p = path.join(out_dir, `section_${String(i).padStart(2, '0')}${id ? '_' + id : ''}.png`);
      await els[i].screenshot({path: p});
      console.log(p);
    }
  } finally {
    await close();
  }
})().catch(e => { console.error(e); process.exit(1); });
