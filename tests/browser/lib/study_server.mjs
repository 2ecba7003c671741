// `keypose study serve` for the browser tests (study.test.mjs, study_controls.test.mjs).
import { spawn } from 'node:child_process';

/** Starts `CLI study serve STUDY --db DB --port PORT` (0: any free port); resolves once it prints
 *  its address, with {child, out, err, url, exited}; rejects if it exits before serving. */
export function serveStudy(cli, study, db, port = 0) {
  return new Promise((resolve, reject) => {
    const child = spawn(cli, ['study', 'serve', study, '--db', db, '--port', String(port)],
                        { stdio: ['ignore', 'pipe', 'pipe'] });
    const server = { child, out: '', err: '', url: null };
    server.exited = new Promise((done) => child.on('exit', (code, signal) => done({ code, signal })));
    child.stdout.on('data', (d) => {
      server.out += d;
      const m = server.out.match(/^serving {2}(http:\/\/127\.0\.0\.1:\d+)\//m);
      if (m && !server.url) { server.url = m[1]; resolve(server); }
    });
    child.stderr.on('data', (d) => { server.err += d; });
    server.exited.then(({ code, signal }) => {
      if (!server.url) reject(new Error(`the server exited (${code ?? signal}) before serving:\n${server.out}${server.err}`));
    });
  });
}
