# A Kubernetes Indexed Job: one shard of the requests file per completion index, every pod
# writing into one shared volume (docs/BATCH.md). A pod that fails is retried with the same
# index, and --resume skips what its earlier try finished (manifest.jsonl in the volume).
#   kubectl apply -f deploy/k8s/toho-indexed-job.yaml
# Set completions (= shards) and the image; the volume holds requests.jsonl and the outputs.
apiVersion: batch/v1
kind: Job
metadata:
  name: toho-batch
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 8
  backoffLimitPerIndex: 3
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: toho
          image: toho-vk:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec toho generate --requests /data/requests.jsonl --out /data/out
              --shard "${JOB_COMPLETION_INDEX}/16" --resume --quiet
          env:
            - name: OMP_NUM_THREADS
              value: "2"
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {cpu: "2", memory: 4Gi}
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: toho-data
