// Validates deploy/k8s/toho-indexed-job.yaml against the Kubernetes batch/v1 Job schema
// (kubernetes-models, from scripts/install-k8s-validator.sh) and checks what the shards rely
// on: an Indexed Job whose command passes JOB_COMPLETION_INDEX/completions to --shard with
// --resume.
//   node tests/deploy/validate_k8s.js deploy/k8s/toho-indexed-job.yaml
const fs = require("fs");
const path = require("path");
const modules = path.join(__dirname, "..", "..", "tools", "k8s-validator", "node_modules");
const yaml = require(path.join(modules, "js-yaml"));
const { Job } = require(path.join(modules, "kubernetes-models", "batch", "v1", "Job"));

const file = process.argv[2];
const doc = yaml.load(fs.readFileSync(file, "utf8"));
try {
  new Job(doc).validate();
} catch (e) {
  console.error(`${file}: not a valid batch/v1 Job: ${e.message}`);
  process.exit(1);
}
const spec = doc.spec;
const command = spec.template.spec.containers[0].args.join(" ");
const problems = [];
if (spec.completionMode !== "Indexed") problems.push("completionMode is not Indexed");
if (!command.includes(`--shard "\${JOB_COMPLETION_INDEX}/${spec.completions}"`)) {
  problems.push(`the command does not shard by JOB_COMPLETION_INDEX/${spec.completions}: ${command}`);
}
if (!command.includes("--resume")) problems.push("the command does not --resume");
if (problems.length) {
  console.error(`${file}: ${problems.join("; ")}`);
  process.exit(1);
}
console.log(`${file}: a valid batch/v1 Job (kubernetes-models schema), ${spec.completions} indexed shards`);
