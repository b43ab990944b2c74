# Kubernetes Indexed Job: 4 pods, pod i runs shard i+1 of 4 (mechlab reads
# JOB_COMPLETION_INDEX; the count comes from MECHLAB_SHARD_COUNT, which must
# equal `completions`). Shards write to a shared volume; merge them after
# the Job completes, e.g. with
#   kubectl run mechlab-merge --image=... -- mechlab merge /results/shard-* --out /results/merged
# The image is yours: any image with the mechlab binary on PATH.
apiVersion: batch/v1
kind: Job
metadata:
  name: mechlab-catalog
spec:
  completions: 4
  parallelism: 4
  completionMode: Indexed
  backoffLimitPerIndex: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: mechlab
          image: registry.example/mechlab:latest
          command: ["sh", "-c"]
          # Exit 1 (a check failed) is a result, not a pod failure: keep it in results.json.
          args:
            - mechlab check --out /results/shard-$((JOB_COMPLETION_INDEX + 1)); test $? -le 1
          env:
            - name: MECHLAB_SHARD_COUNT
              value: "4"
          resources:
            requests:
              cpu: "2"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: mechlab-results
