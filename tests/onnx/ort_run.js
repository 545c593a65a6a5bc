#!/usr/bin/env node
// Runs ONNX files in ONNX Runtime (onnxruntime-node, its bundled CPU build) for ort_test.cc.
// Usage: node ort_run.js JOBS.json
//   JOBS.json: [{"model": "m.onnx", "input": "x.f32", "dims": [batch, C, T], "output": "y.json"}, ...]
//   x.f32: the input tensor, float32 little-endian, row-major. y.json gets
//   {"outputs": [{"name", "dims", "data"}, ...]} in the session's output order (the graph's).
// One process for every job, so ONNX Runtime loads once. Prints "onnxruntime-node VERSION";
// exits 1 with the error on stderr when a model does not load or run.
'use strict';
const fs = require('fs');
const ort = require('onnxruntime-node');  // resolved from tests/onnx/node_modules

async function runJob(job) {
  // One thread, the default (full) graph optimisation: how a user would run the file.
  const session = await ort.InferenceSession.create(job.model, {intraOpNumThreads: 1, interOpNumThreads: 1});
  if (session.inputNames.length !== 1) throw new Error(`${job.model}: ${session.inputNames.length} inputs, want 1`);
  const bytes = fs.readFileSync(job.input);
  const count = job.dims.reduce((a, b) => a * b, 1);
  if (bytes.length !== 4 * count) throw new Error(`${job.input}: ${bytes.length} bytes for dims ${job.dims}`);
  // Copied: a Buffer's byteOffset need not be a multiple of 4.
  const data = new Float32Array(new Uint8Array(bytes).buffer);
  const results = await session.run({[session.inputNames[0]]: new ort.Tensor('float32', data, job.dims)});
  const outputs = session.outputNames.map((name) => {
    const t = results[name];
    if (t.type !== 'float32') throw new Error(`${job.model}: output ${name} is ${t.type}, want float32`);
    return {name, dims: t.dims, data: Array.from(t.data)};  // float32 -> double: exact in JSON
  });
  fs.writeFileSync(job.output, JSON.stringify({outputs}));
  await session.release();
}

async function main() {
  if (process.argv.length !== 3) throw new Error('usage: node ort_run.js JOBS.json');
  const jobs = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
  console.log(`onnxruntime-node ${ort.env.versions.node}`);
  for (const job of jobs) await runJob(job);
}

main().catch((e) => {
  console.error(`ort_run.js: ${e && e.message ? e.message : e}`);
  process.exit(1);
});
