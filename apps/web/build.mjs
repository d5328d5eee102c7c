// Bundles src/main.js with its npm dependencies into one script, OUT_DIR/viewer.js, that
// `vertiport view` inlines into its HTML page. Usage: node build.mjs OUT_DIR
// (OUT_DIR holds node_modules, installed there by `npm ci` from this folder's lockfile).
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const outDir = path.resolve(process.argv[2] ?? '.');
// esbuild is installed in OUT_DIR/node_modules, not beside this file.
const esbuild = createRequire(path.join(outDir, 'package.json'))('esbuild');

await esbuild.build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  outfile: path.join(outDir, 'viewer.js'),
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['es2020'],
  // Dependencies live in the build tree, not beside the sources.
  nodePaths: [path.join(outDir, 'node_modules')],
  legalComments: 'none',
  logLevel: 'warning',
});
