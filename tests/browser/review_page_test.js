// Usage: node review_page_test.js review.html scores.json OUT_DIR
// Opens the review page in headless Chromium, acts as a reviewer who knows the truth (the synthetic
// scene's scores say which tracks truly failed): key 2 (drop + failed) for those, key 1 (keep + ok)
// for the others, checks the progress line, clicks "Save decisions.csv", and waits for the download
// in OUT_DIR. The shell driver then scores the file with `trajcast review`.
'use strict';
const fs = require('fs');
const path = require('path');
const {launch, fail} = require('./browser');

(async () => {
  const [page_path, scores_path, out_dir] = process.argv.slice(2);
  const scores = JSON.parse(fs.readFileSync(scores_path, 'utf8'));
  const truly = new Map(scores.per_track.map(t => [String(t.track_id), t.truly_failed]));
  const {browser, close} = await launch();
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1280, height: 900});
    const external = [];
    page.on('request', r => { if (!/^(data:|blob:|file:)/.test(r.url())) external.push(r.url()); });
    const errors = [];
    page.on('pageerror', e => errors.push(String(e)));
    await page.goto('file://' + path.resolve(page_path), {waitUntil: 'load'});
    await page.waitForFunction('window.trajcastReview !== undefined');
    const tracks = await page.evaluate(() => JSON.parse(document.getElementById('data').textContent).tracks
        .map(t => ({sequence: t.sequence, track_id: t.track_id, failed: t.failed, img: !!t.img})));
    if (tracks.length === 0) fail('the page lists no tracks');
    if (tracks.length !== scores.tracks) fail(`page has ${tracks.length} tracks, scores ${scores.tracks}`);
    if (!tracks.every(t => t.img)) fail('a track has no strip');
    // Every strip decodes.
    const broken = await page.evaluate(async () => {
      const imgs = [...document.images];
      imgs.forEach(i => { i.loading = 'eager'; });
      await Promise.all(imgs.map(i => i.decode().catch(() => null)));
      return imgs.filter(i => !(i.complete && i.naturalWidth > 0)).length;
    });
    if (broken) fail(`${broken} strip image(s) did not decode`);
    await page.screenshot({path: path.join(out_dir, 'review_page_start.png')});
    // The reviewer: one key per track, in page order (the page advances by itself).
    let expect_failed = 0;
    for (const t of tracks) {
      const f = truly.get(String(t.track_id));
      if (f === undefined) fail(`track ${t.track_id} has no truth`);
      if (f) expect_failed++;
      await page.keyboard.press(f ? '2' : '1');
    }
    const progress = await page.$eval('#progress', e => e.textContent);
    if (!progress.startsWith(`${tracks.length} of ${tracks.length} decided, ${tracks.length} labelled`)) fail('progress says: ' + progress);
    // Undo/redo of one track with single keys: the page stays on the last track after the last
    // decision; up and down again, clear it, set its two fields one key each.
    await page.keyboard.press('p');
    await page.keyboard.press('j');
    await page.keyboard.press('u');
    const after_clear = await page.$eval('#progress', e => e.textContent);
    if (!after_clear.startsWith(`${tracks.length - 1} of`)) fail('clear did not undo a decision: ' + after_clear);
    const last = tracks[tracks.length - 1];
    const lf = truly.get(String(last.track_id));
    await page.keyboard.press(lf ? 'd' : 'k');
    await page.keyboard.press(lf ? 'f' : 'o');
    await page.screenshot({path: path.join(out_dir, 'review_page_done.png')});
    // Save through the button; Chromium writes the download into out_dir.
    const cdp = await page.createCDPSession();
    await cdp.send('Browser.setDownloadBehavior', {behavior: 'allow', downloadPath: path.resolve(out_dir), eventsEnabled: true});
    const target = path.join(out_dir, 'decisions.csv');
    fs.rmSync(target, {force: true});
    await page.click('#save');
    const t0 = Date.now();
    while (!fs.existsSync(target) && Date.now() - t0 < 15000) await new Promise(r => setTimeout(r, 100));
    if (!fs.existsSync(target)) { fail('no decisions.csv was downloaded'); return; }
    await new Promise(r => setTimeout(r, 300));
    const saved = fs.readFileSync(target, 'utf8');
    const hook = await page.evaluate(() => window.trajcastReview.csv());
    if (saved !== hook) fail('the downloaded file differs from window.trajcastReview.csv()');
    const rows = saved.split('\n').filter(l => l && !l.startsWith('#'));
    if (rows[0] !== 'sequence,track_id,decision,label') fail('header: ' + rows[0]);
    if (rows.length !== tracks.length + 1) fail(`${rows.length - 1} decision rows for ${tracks.length} tracks`);
    const drops = rows.filter(r => r.endsWith(',drop,failed')).length;
    if (drops !== expect_failed) fail(`${drops} drop,failed rows, expected ${expect_failed}`);
    if (external.length) fail('requests outside the file: ' + external.join(' '));
    if (errors.length) fail('page errors: ' + errors.join(' | '));
    console.log(`review page: ${tracks.length} tracks decided by keyboard (${expect_failed} dropped as failed), saved ${target}`);
  } finally {
    await close();
  }
})().catch(e => { console.error(e); process.exit(1); });
