// Vite config for the browser app. Root is web/, the demo assets come from ../public, and the solver's
// wasm package (built by `node scripts/setup.mjs --web`) is imported from ../solver-wasm/pkg.
// `base: './'` makes every URL in the build relative, so the static site works from any path.
import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vite';

const webDir = fileURLToPath(new URL('.', import.meta.url));
const repoDir = fileURLToPath(new URL('..', import.meta.url));

// GARMENT_SOLVER_PKG=pkg-test builds the app on the test build of the solver instead (features bench
// and debug-faults, `node scripts/setup.mjs --test`): tests/e2e/robustness.test.mjs only, for the
// fault hook `debug_panic`. `npm start` and `npm run build` leave it unset and ship solver-wasm/pkg.
const solverPkg = process.env.GARMENT_SOLVER_PKG || 'pkg';
if (!/^pkg(-[a-z]+)*$/.test(solverPkg)) throw new Error(`GARMENT_SOLVER_PKG: '${solverPkg}' is not a package folder of solver-wasm/ (pkg, pkg-test)`);

export default defineConfig({
  root: webDir,
  base: './',
  publicDir: `${repoDir}public`,
  build: {
    outDir: `${webDir}dist`,
    emptyOutDir: true,
    // public/ already has an assets/ folder (the demo meshes): keep the bundle's files apart from it.
    assetsDir: 'static',
    target: 'es2022',
    // three.js alone is ~550 kB minified and the first view needs all of it: splitting would not help.
    chunkSizeWarningLimit: 800,
  },
  // the source imports ../solver-wasm/pkg/...: another package answers for it when asked (above)
  resolve: solverPkg === 'pkg' ? {} : { alias: [{ find: /^(?:\.\.\/)+solver-wasm\/pkg\//, replacement: `${repoDir}solver-wasm/${solverPkg}/` }] },
  worker: { format: 'es' },
  // Pre-bundled up front, so the dev server never finds them mid-load and reloads the page.
  optimizeDeps: { include: ['three', 'three/addons/controls/OrbitControls.js', 'three-mesh-bvh', 'fflate'] },
  server: {
    fs: { allow: [webDir, `${repoDir}solver-wasm/${solverPkg}`, `${repoDir}node_modules`, `${repoDir}public`] },
  },
});
