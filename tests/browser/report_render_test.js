// Usage: node report_render_test.js report.html OUT_DIR
// Renders the report in headless Chromium with every request outside the file refused, checks that
// every image is an embedded data URI that decodes, that nothing else references anything outside
// the file, and takes screenshots (top of the page and the whole page).
'use strict';
const path = require('path');
const {launch, fail} = require('./browser');

(async () => {
  const [report, out_dir] = process.argv.slice(2);
  const {browser, close} = await launch();
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1280, height: 1000});
    const url = 'file://' + path.resolve(report);
    const external = [];
    await page.setRequestInterception(true);
    page.on('request', r => {
      const u = r.url();
      if (u === url || u.startsWith('data:')) { r.continue(); return; }
      external.push(u);
      r.abort();
    });
    const errors = [];
    page.on('pageerror', e => errors.push(String(e)));
    await page.goto(url, {waitUntil: 'load'});
    const info = await page.evaluate(async () => {
      const imgs = [...document.images];
      await Promise.all(imgs.map(i => i.decode().catch(() => null)));
      const refs = [...document.querySelectorAll('[src],[href],link,script[src],iframe,object,embed,video,audio,source')]
          .map(e => e.getAttribute('src') || e.getAttribute('href') || e.tagName);
      return {
        images: imgs.length,
        not_data: imgs.filter(i => !/^data:image\/(png|jpeg);base64,/.test(i.getAttribute('src'))).map(i => i.getAttribute('src').slice(0, 80)),
        broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).length,
        refs: refs.filter(r => !(r.startsWith('data:') || r.startsWith('#'))),
        sections: document.querySelectorAll('section').length,
        tables: document.querySelectorAll('table').length,
        not_run: [...document.querySelectorAll('.notrun')].map(e => e.textContent),
        height: document.body.scrollHeight,
      };
    });
    if (info.images === 0) fail('no images');
    if (info.not_data.length) fail('images not embedded: ' + info.not_data.join(' '));
    if (info.broken) fail(`${info.broken} image(s) did not decode`);
    if (info.refs.length) fail('references outside the file: ' + info.refs.join(' '));
    if (external.length) fail('requests outside the file: ' + external.join(' '));
    if (errors.length) fail('page errors: ' + errors.join(' | '));
    const min_images = Number(process.env.MIN_IMAGES || 1);
    if (info.images < min_images) fail(`${info.images} images, expected at least ${min_images}`);
    await page.screenshot({path: path.join(out_dir, 'report_top.png')});
    await page.screenshot({path: path.join(out_dir, 'report_full.png'), fullPage: true});
    console.log(`report: ${info.sections} sections, ${info.tables} tables, ${info.images} embedded images, page ${info.height} px; ` +
                `not run: ${info.not_run.length ? info.not_run.join(' | ') : 'none'}; screenshots in ${out_dir}`);
  } finally {
    await close();
  }
})().catch(e => { console.error(e); process.exit(1); });
