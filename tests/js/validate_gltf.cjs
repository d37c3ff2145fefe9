// Validate glTF files with the Khronos glTF validator (npm gltf-validator); one JSON report per
// file on stdout, as a JSON array: [{file, errors, warnings, infos, hints, messages}, ...].
// Usage: NODE_PATH=.cache/npm/node_modules node tests/js/validate_gltf.cjs FILE...
"use strict";
const fs = require("fs");
const path = require("path");
const validator = require("gltf-validator");

async function validate(file) {
    const data = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(data, {
        uri: path.basename(file),
        maxIssues: 100,
        externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}: none expected`)),
    });
    const issues = report.issues;
    return {
        file, errors: issues.numErrors, warnings: issues.numWarnings, infos: issues.numInfos, hints: issues.numHints,
        messages: issues.messages.map((m) => `${["error", "warning", "info", "hint"][m.severity]} ${m.code} ${m.pointer || ""}: ${m.message}`),
    };
}

(async () => {
    const out = [];
    for (const file of process.argv.slice(2)) out.push(await validate(file));
    process.stdout.write(JSON.stringify(out) + "\n");
})().catch((err) => { console.error(String(err)); process.exit(1); });
