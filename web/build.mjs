// Bundles the replay page's script (src/main.js and three.js) into one IIFE file for the
// arcnav CLI to inline into replay.html. Usage: node build.mjs OUT.js
import { build } from 'esbuild';
import { fileURLToPath } from 'node:url';
import path from 'node:path';

const out = process.argv[2];
if (!out) {
  console.error('usage: node build.mjs OUT.js');
  process.exit(2);
}
const here = path.dirname(fileURLToPath(import.meta.url));
await build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  outfile: out,
  bundle: true,
  format: 'iife',
  minify: true,
  // DecompressionStream and replaceChildren: Chromium 86+, Firefox 113+, Safari 16.4+.
  target: ['chrome86', 'firefox113', 'safari16.4'],
  legalComments: 'eof',
  logLevel: 'warning',
});
