// widget-demo.html's script, a file of its own so the page's Content Security Policy needs no inline script.
const models = new URLSearchParams(location.search).get('models');
if (models) for (const el of document.querySelectorAll('motion-scribe')) el.models = models;

const driven = document.getElementById('driven');
const log = (line) => { const out = document.getElementById('events'); out.textContent += `${line}\n`; out.scrollTop = out.scrollHeight; };
for (const type of ['load', 'progress', 'generated', 'play', 'pause', 'error']) {
  driven.addEventListener(type, (e) => { if (type !== 'progress') log(`${type} ${JSON.stringify(e.detail)}`); });
}
const save = (file) => {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(file);
  a.download = file.name;
  a.click();
};
document.getElementById('form').addEventListener('submit', (e) => {
  e.preventDefault();
  driven.generate({ prompt: document.getElementById('prompt').value, seconds: 'auto' }).catch(() => {});
});
document.getElementById('play').onclick = () => driven.play();
document.getElementById('pause').onclick = () => driven.pause();
document.getElementById('half').onclick = () => { driven.timeScale = driven.timeScale === 1 ? 0.5 : 1; };
document.getElementById('json').onclick = () => driven.export('motion-json').then(save, () => {});
document.getElementById('png').onclick = () => driven.export('png-frames', { preset: 'controlnet-512' }).then(save, () => {});

const query = new URLSearchParams({ prompt: 'a person turns around', seed: '5', autoplay: '', loop: '', controls: '', 'allow-origins': location.origin });
if (models) query.set('models', models);
const frame = document.getElementById('embed');
frame.src = `./embed.html?${query}`;
window.addEventListener('message', (e) => {
  if (e.source === frame.contentWindow && e.origin === location.origin && e.data?.event === 'generated') log(`embed generated ${JSON.stringify(e.data.detail)}`);
});
