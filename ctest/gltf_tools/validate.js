// Validates glTF files with the Khronos glTF-Validator (npm gltf-validator, pinned in package.json).
// Usage: node validate.js FILE...   One JSON line per file on stdout:
//   {"file": ..., "errors": n, "warnings": n, "infos": n, "codes": {"E ACCESSOR_NON_CLAMPED": 3, ...}, "first": [...]}
// External buffers and images of a .gltf are read from beside it (a missing one is the
// validator's IO_ERROR, as for any viewer). Exit status 2 when the validator is not installed.
'use strict';
const fs = require('fs');
const path = require('path');

let validator;
try {
  validator = require('gltf-validator');
} catch (e) {
  console.error('CANOPY_NO_NODE: gltf-validator is not installed here (scripts/install-deps installs it)');
  process.exit(2);
}

async function validate(file) {
  const dir = path.dirname(file);
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,  // all of them
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        try {
          resolve(new Uint8Array(fs.readFileSync(path.join(dir, decodeURIComponent(uri)))));
        } catch (e) {
          reject(e.toString());
        }
      }),
  });
  const codes = {};
  const first = [];
  for (const m of report.issues.messages) {
    const key = ['E', 'W', 'I', 'H'][m.severity] + ' ' + m.code;
    codes[key] = (codes[key] || 0) + 1;
    if (m.severity <= 1 && first.length < 5) first.push(`${key} ${m.pointer || ''}: ${m.message}`);
  }
  return {file, errors: report.issues.numErrors, warnings: report.issues.numWarnings, infos: report.issues.numInfos, codes, first};
}

(async () => {
  for (const file of process.argv.slice(2)) {
    try {
      console.log(JSON.stringify(await validate(file)));
    } catch (e) {
      console.log(JSON.stringify({file, failure: String(e)}));
    }
  }
})();
