# Quarry's k-d regions as Kubernetes Jobs (docs/distributed.md).
# All three Jobs mount one ReadWriteMany volume, `quarry-data`, at /data, which
# holds the input (/data/pit.xyz here). Replace the image with one that holds the
# `quarry` binary. Apply the sections one after the other: the region Job's
# `completions` is the number of regions the plan made: fill in REGIONS with
# `envsubst '${REGIONS}'` (that variable only: the pods' $JOB_COMPLETION_INDEX must stay).
# plan
apiVersion: batch/v1
kind: Job
metadata:
  name: quarry-plan
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: plan
          image: registry.example.com/quarry:latest
          command: ["quarry", "points2tss", "--plan", "/data/plan", "--regions", "131072", "/data/pit.xyz"]
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: quarry-data }
---
# regions
apiVersion: batch/v1
kind: Job
metadata:
  name: quarry-regions
spec:
  completionMode: Indexed
  completions: ${REGIONS}
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: region
          image: registry.example.com/quarry:latest
          command: ["sh", "-c", "exec quarry points2tss --region /data/plan \"$JOB_COMPLETION_INDEX\""]
          resources:
            requests: { cpu: "1", memory: 512Mi }
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: quarry-data }
---
# merge
apiVersion: batch/v1
kind: Job
metadata:
  name: quarry-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/quarry:latest
          command: ["quarry", "points2tss", "--merge", "/data/plan", "-o", "/data/pit.tss"]
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: quarry-data }
