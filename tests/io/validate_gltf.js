// Runs Khronos' glTF-Validator (npm gltf-validator) on one .gltf file and prints its
// report as JSON; external resources (buffers, images) are read relative to the file.
// Usage: node validate_gltf.js VALIDATOR_DIR FILE.gltf. Exit 0 with a report, 2 when
// the validator could not run.
const fs = require('fs');
const path = require('path');
const [validatorDir, file] = process.argv.slice(2);
const validator = require(validatorDir);
const dir = path.dirname(file);
validator
    .validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      format: 'gltf',
      maxIssues: 0,
      externalResourceFunction: (uri) => new Promise((resolve, reject) => {
        fs.readFile(path.join(dir, decodeURIComponent(uri)),
                    (err, data) => err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
    })
    .then((report) => console.log(JSON.stringify(report, null, 2)))
    .catch((error) => {
      console.error('glTF-Validator failed: ' + error);
      process.exit(2);
    });
