// The Khronos glTF validator over .glb files: node gltf_validate.cjs FILE...
// Prints one JSON line per file: {"file", "errors", "warnings", "infos", "messages"}
// (messages: the first errors and warnings, code and pointer). Exits 1 on a file it
// cannot read.
"use strict";
const fs = require("node:fs");
const validator = require("gltf-validator");

async function main() {
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: file,
      maxIssues: 100,
    });
    const issues = report.issues;
    const messages = issues.messages
      .filter((m) => m.severity <= 1)
      .slice(0, 10)
      .map((m) => `${m.code} ${m.pointer || ""} ${m.message}`);
    console.log(
      JSON.stringify({
        file,
        errors: issues.numErrors,
        warnings: issues.numWarnings,
        infos: issues.numInfos,
        messages,
      })
    );
  }
}

main().catch((e) => {
  console.error(`gltf_validate: ${e.message || e}`);
  process.exit(1);
});
