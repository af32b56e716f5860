// `texforge view` as a child process for the browser tests (viewer_browser, viewer_look,
// viewer_optimized). startView resolves with the URL the server prints; stopView stops it with
// SIGINT and resolves with how it exited; stopAllViews kills whatever is still running: call it in
// the test's last `finally`, so a failed test leaves no server behind.
import { spawn } from 'node:child_process';

const running = new Set();

export function startView(texforge, args) {
  const child = spawn(texforge, ['view', ...args, '--no-browser'], { stdio: ['ignore', 'pipe', 'pipe'] });
  running.add(child);
  child.on('exit', () => running.delete(child));
  let err = '';
  child.stderr.on('data', (d) => { err += d; });
  return new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error('no URL from texforge view: ' + text + err)), 20000);
    child.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/(http:\/\/[^\s]+)/);
      if (m) { clearTimeout(timer); resolve({ child, url: m[1], stderr: () => err }); }
    });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`texforge view exited ${code}: ${err}`)); });
  });
}

export function stopView(s) {
  return new Promise((resolve) => {
    const t0 = Date.now();
    s.child.removeAllListeners('exit');
    s.child.on('exit', (code, signal) => { running.delete(s.child); resolve({ code, signal, ms: Date.now() - t0 }); });
    s.child.kill('SIGINT');
  });
}

export function stopAllViews() {
  for (const child of running) child.kill('SIGKILL');
  running.clear();
}
