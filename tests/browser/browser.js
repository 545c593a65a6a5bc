// Starts Debian's Chromium headless with the flags this machine needs (no network, no first-run,
// a fresh profile), through puppeteer-core. CHROMIUM overrides the binary.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const puppeteer = require('puppeteer-core');

async function launch() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'trajcast-chromium-'));
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    userDataDir: profile,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--disable-dev-shm-usage', '--allow-file-access-from-files'],
  });
  const close = async () => { await browser.close(); fs.rmSync(profile, {recursive: true, force: true}); };
  return {browser, close};
}

function fail(msg) { console.error('FAIL: ' + msg); process.exitCode = 1; }

module.exports = {launch, fail};
