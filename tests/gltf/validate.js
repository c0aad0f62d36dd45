// Validates .glb/.gltf files with the Khronos glTF-Validator.
//   node tests/gltf/validate.js <path to the gltf-validator package> <file>...
// Prints one JSON line per file ({file, errors, warnings, infos, hints, messages}) and exits
// 1 when a file has an error, 2 when the validator itself failed.
const path = require("path");
const fs = require("fs");
const validator = require(path.resolve(process.argv[2]));

(async () => {
  let failed = false;
  for (const file of process.argv.slice(3)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: file,
      maxIssues: 100,
    });
    const i = report.issues;
    const messages = i.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ""}: ${m.message}`);
    console.log(JSON.stringify({
      file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints,
      messages,
    }));
    if (i.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
})().catch((e) => {
  console.error(e);
  process.exit(2);
});
