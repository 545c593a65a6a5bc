#include "toolchain/report/review_page.h"

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>
#include <utility>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/report/util.h"

namespace trajcast::report {
namespace fs = std::filesystem;

namespace {

// The page. %TITLE% and %DATA% are replaced; everything else is literal. No external references:
// no fonts, scripts, stylesheets or images from anywhere but this file.
constexpr const char* kPage = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>%TITLE%</title>
<style>
body{font-family:system-ui,sans-serif;margin:0;background:#f4f4f4;color:#222}
header{position:sticky;top:0;background:#fff;border-bottom:1px solid #ccc;padding:8px 16px;z-index:2}
h1{font-size:18px;margin:0 0 4px 0}
.bar{height:8px;background:#ddd;border-radius:4px;overflow:hidden;margin:4px 0}
.bar div{height:100%;background:#0072b2;width:0}
.keys{font-size:12px;color:#555}
kbd{border:1px solid #aaa;border-radius:3px;padding:0 3px;background:#fafafa;font-size:11px}
main{padding:12px 16px}
.card{background:#fff;border:2px solid #ddd;border-radius:6px;margin:0 0 12px 0;padding:8px}
.card.current{border-color:#0072b2;box-shadow:0 0 0 2px #0072b255}
.card.done{opacity:.75}
.card h2{font-size:15px;margin:0 0 4px 0;display:flex;gap:10px;align-items:center;flex-wrap:wrap}
.flag{padding:1px 6px;border-radius:3px;color:#fff;font-size:12px}
.flag.bad{background:#c0392b}.flag.good{background:#27ae60}
.card img{max-width:100%;max-height:calc(100vh - 230px);display:block;margin:4px 0}
button{font-size:13px;padding:4px 10px;margin-right:4px;border:1px solid #888;border-radius:4px;background:#f8f8f8;cursor:pointer}
button.on{background:#0072b2;color:#fff;border-color:#0072b2}
button.drop.on,button.failed.on{background:#c0392b;border-color:#c0392b}
#save{background:#222;color:#fff}
.nostrip{color:#a00;font-style:italic}
.muted{color:#666;font-size:12px}
</style></head><body>
<header>
<h1>%TITLE%</h1>
<div id="progress">0 of 0 decided</div>
<div class="bar"><div id="progressbar"></div></div>
<button id="save" title="s">Save decisions.csv</button>
<button id="next-undecided" title="next undecided track">Next undecided</button>
<span class="keys"><kbd>1</kbd> keep+ok+next <kbd>2</kbd> drop+failed+next <kbd>3</kbd> keep+failed+next
&middot; <kbd>k</kbd> keep <kbd>d</kbd> drop <kbd>f</kbd> failed <kbd>o</kbd> ok <kbd>u</kbd> clear
&middot; <kbd>j</kbd>/<kbd>&darr;</kbd> next <kbd>p</kbd>/<kbd>&uarr;</kbd> previous &middot; <kbd>s</kbd> save</span>
<div class="muted">Saved file: <code>sequence,track_id,decision,label</code>, the format <code>trajcast review --decisions</code> reads. Undecided tracks are left out (trajcast review keeps them and warns).</div>
</header>
<main id="tracks"></main>
<script type="application/json" id="data">%DATA%</script>
<script>
(function(){
'use strict';
const data = JSON.parse(document.getElementById('data').textContent);
const tracks = data.tracks;
const storeKey = 'trajcast-review:' + data.id;
let state = {};
try { state = JSON.parse(localStorage.getItem(storeKey) || '{}'); } catch (e) { state = {}; }
let current = 0;
const main = document.getElementById('tracks');
const cards = [];
function key(t){ return t.sequence + '/' + t.track_id; }
function st(t){ const k = key(t); if (!state[k]) state[k] = {decision:'', label:''}; return state[k]; }
function persist(){ try { localStorage.setItem(storeKey, JSON.stringify(state)); } catch (e) {} }
tracks.forEach(function(t, i){
  const c = document.createElement('section');
  c.className = 'card'; c.id = 'track-' + i; c.dataset.index = i;
  const h = document.createElement('h2');
  h.innerHTML = '<span></span>';
  h.firstChild.textContent = (i + 1) + '. ' + t.sequence + ' / track ' + t.track_id +
      (t.cls ? ' \u00b7 ' + t.cls : '') + ' \u00b7 frames ' + t.first_frame + '\u2013' + t.last_frame;
  const f = document.createElement('span');
  f.className = 'flag ' + (t.failed ? 'bad' : 'good');
  f.textContent = (t.failed ? 'automatic: FAILED' : 'automatic: ok') +
      (t.has_kl ? '  (KL to vehicle ' + t.kl_positive.toFixed(3) + ', to surroundings ' + t.kl_negative.toFixed(3) + ')' : '');
  h.appendChild(f);
  c.appendChild(h);
  const b = document.createElement('div');
  c.appendChild(b);  // the buttons above the strip: they stay on screen with the strip
  if (t.img) { const im = document.createElement('img'); im.src = t.img; im.alt = 'strip of ' + key(t); im.loading = 'lazy'; c.appendChild(im); }
  else { const p = document.createElement('p'); p.className = 'nostrip'; p.textContent = 'no strip for this track'; c.appendChild(p); }
  [['keep','decision','keep'],['drop','decision','drop'],['failed','label','failed'],['ok','label','ok']].forEach(function(s){
    const btn = document.createElement('button');
    btn.textContent = s[0]; btn.className = s[0]; btn.dataset.field = s[1]; btn.dataset.value = s[2];
    btn.addEventListener('click', function(ev){ ev.stopPropagation(); current = i; set(s[1], s[2]); });
    b.appendChild(btn);
  });
  c.addEventListener('click', function(){ select(i, false); });
  main.appendChild(c);
  cards.push(c);
});
function render(i){
  const t = tracks[i], s = st(t), c = cards[i];
  c.querySelectorAll('button').forEach(function(btn){ btn.classList.toggle('on', s[btn.dataset.field] === btn.dataset.value); });
  c.classList.toggle('done', s.decision !== '');
}
function progress(){
  let d = 0, l = 0;
  tracks.forEach(function(t){ const s = st(t); if (s.decision) d++; if (s.label) l++; });
  document.getElementById('progress').textContent = d + ' of ' + tracks.length + ' decided, ' + l + ' labelled' +
      (tracks.length ? '' : ' (no tracks)') + ' \u00b7 current: ' + (tracks.length ? (current + 1) : 0);
  document.getElementById('progressbar').style.width = (tracks.length ? 100 * d / tracks.length : 0) + '%';
}
function select(i, scroll){
  if (!tracks.length) return;
  current = Math.max(0, Math.min(tracks.length - 1, i));
  cards.forEach(function(c, j){ c.classList.toggle('current', j === current); });
  if (scroll) cards[current].scrollIntoView({block:'center'});
  progress();
}
function set(field, value){
  if (!tracks.length) return;
  const s = st(tracks[current]);
  s[field] = value; persist(); render(current); progress();
}
function clear(){ if (!tracks.length) return; state[key(tracks[current])] = {decision:'', label:''}; persist(); render(current); progress(); }
function csv(){
  let out = '# decisions from the trajcast review page (' + data.title.replace(/[\r\n]/g, ' ') + ')\n';
  out += 'sequence,track_id,decision,label\n';
  tracks.forEach(function(t){ const s = st(t); if (s.decision) out += t.sequence + ',' + t.track_id + ',' + s.decision + ',' + s.label + '\n'; });
  return out;
}
function save(){
  const blob = new Blob([csv()], {type:'text/csv'});
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob); a.download = 'decisions.csv';
  document.body.appendChild(a); a.click();
  setTimeout(function(){ URL.revokeObjectURL(a.href); a.remove(); }, 1000);
}
function nextUndecided(){
  for (let k = 1; k <= tracks.length; ++k) { const j = (current + k) % tracks.length; if (!st(tracks[j]).decision) { select(j, true); return; } }
}
document.getElementById('save').addEventListener('click', save);
document.getElementById('next-undecided').addEventListener('click', nextUndecided);
document.addEventListener('keydown', function(e){
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  const k = e.key;
  const both = function(d, l){ set('decision', d); set('label', l); select(current + 1, true); };
  if (k === '1') both('keep', 'ok');
  else if (k === '2') both('drop', 'failed');
  else if (k === '3') both('keep', 'failed');
  else if (k === 'k') set('decision', 'keep');
  else if (k === 'd') set('decision', 'drop');
  else if (k === 'f') set('label', 'failed');
  else if (k === 'o') set('label', 'ok');
  else if (k === 'u') clear();
  else if (k === 'j' || k === 'n' || k === 'ArrowDown') select(current + 1, true);
  else if (k === 'p' || k === 'ArrowUp') select(current - 1, true);
  else if (k === 's') save();
  else return;
  e.preventDefault();
});
tracks.forEach(function(t, i){ render(i); });
select(0, false);
window.trajcastReview = {csv: csv, save: save, tracks: tracks.length, state: function(){ return state; }};
})();
</script></body></html>
)HTML";

void ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  for (size_t p = s->find(from); p != std::string::npos; p = s->find(from, p + to.size())) s->replace(p, from.size(), to);
}

}  // namespace

ReviewPageStats WriteReviewPage(const std::string& tracks_csv, const std::string& strips_dir,
                                const std::string& out_html) {
  const std::string text = ReadFileText(tracks_csv);
  const formats::TracksFile file = formats::ParseTracksCsv(text, tracks_csv);
  // Strips as `trajcast bootstrap --review` names them: <sequence>_w<k>_t<id>.jpg (.png before 2026-12-16).
  std::map<std::pair<std::string, int64_t>, fs::path> strips;
  if (!strips_dir.empty() && fs::is_directory(strips_dir)) {
    const std::regex name(R"(^(.*)_w(\d+)_t(\d+)\.(jpg|png)$)");
    for (const auto& e : fs::directory_iterator(strips_dir)) {
      std::smatch m;
      const std::string f = e.path().filename().string();
      if (e.is_regular_file() && std::regex_match(f, m, name)) strips[{m[1].str(), std::stoll(m[3].str())}] = e.path();
    }
  }
  ReviewPageStats stats;
  nlohmann::json tracks = nlohmann::json::array();
  for (const auto& t : file.tracks) {
    nlohmann::json j = {{"sequence", t.sequence}, {"track_id", t.track_id}, {"cls", t.cls}, {"failed", t.failed},
                        {"has_kl", file.has_kl}, {"kl_positive", t.kl_positive}, {"kl_negative", t.kl_negative},
                        {"first_frame", t.observations.empty() ? 0 : t.observations.front().frame},
                        {"last_frame", t.observations.empty() ? 0 : t.observations.back().frame}};
    const auto it = strips.find({t.sequence, t.track_id});
    if (it != strips.end()) {
      const std::string bytes = ReadFileText(it->second.string());
      j["img"] = DataUri(ImageMime(bytes), bytes);
      ++stats.with_strip;
    }
    if (t.failed) ++stats.flagged;
    tracks.push_back(std::move(j));
  }
  stats.tracks = file.tracks.size();
  const std::string title = "trajcast review: " + fs::path(tracks_csv).filename().string() + " (" +
                            std::to_string(stats.tracks) + " tracks, " + std::to_string(stats.flagged) +
                            " flagged by the failure test)";
  nlohmann::json data = {{"id", Sha256Hex(text).substr(0, 16)}, {"title", title}, {"tracks", tracks}};
  std::string json = data.dump();
  ReplaceAll(&json, "</", "<\\/");  // never close the script element early
  std::string page = kPage;
  ReplaceAll(&page, "%TITLE%", HtmlEscape(title));
  ReplaceAll(&page, "%DATA%", json);
  stats.bytes = page.size();
  formats::WriteFileAtomically(out_html, page);
  return stats;
}

}  // namespace trajcast::report
